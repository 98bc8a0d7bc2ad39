"""The impact run's static start (mjjoint/impact/start.py): the same whatever the time step, checked for stability."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from mjjoint.engine.scene import Scene
from mjjoint.impact.pulse import Pulse
from mjjoint.impact.run import ImpactCase, RangeWarning, run_impact
from mjjoint.impact.start import START_TIMECONST
from mjjoint.resources import scene_path

STILL = Pulse(np.array([0.0, 1e-3]), np.zeros(2), np.zeros(2), np.zeros(2))


def _start(name: str, timestep: float) -> tuple[np.ndarray, ImpactCase]:
    case = ImpactCase(Scene(str(scene_path(name))), STILL, timestep=timestep)
    return case.scene.data.qpos.copy(), case


@pytest.mark.parametrize("name", ["head_neck_physio.xml", "head_neck.xml"])
def test_two_time_steps_start_from_the_same_rest_state(name):
    """Before, the physiological neck started at C0-C2 -12.0 deg at 1e-5 s and -16.3 deg at 5e-6 s (Newton's
    path from home depended on the run's constraint softness); now both differ by the softness alone (measured:
    6.1e-9 on the physiological neck on its two-joint upper neck, 4.0e-8 rad on its lumped hinge, 5.4e-9 rad on the
    paper's chain; before: 0.075 rad)."""
    q1, c1 = _start(name, 1e-5)
    q2, c2 = _start(name, 5e-6)
    assert np.max(np.abs(q1 - q2)) < 2e-7
    assert c1.start_residual < 1e-6 and c2.start_residual < 1e-6
    m = c2.scene.model
    assert np.all(m.eq_solref[:, 0] == 1e-5) and np.all(m.tendon_solref_lim[:, 0] == 1e-5)  # the run's: 2 dt
    assert np.all(c1.scene.model.eq_solref[:, 0] == START_TIMECONST)


@pytest.mark.slow
def test_the_start_states_its_stability():
    """The paper's chain rests in a stable equilibrium; the physiological neck's start is unstable (omega^2 < 0),
    and the run says so."""
    assert _start("head_neck.xml", 1e-5)[1].start_omega2 > 0.0  # measured 24.0 1/s^2
    assert _start("head_neck_physio.xml", 1e-5)[1].start_omega2 < 0.0  # measured -27.4 1/s^2 (lumped: -4.95)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = run_impact(Scene(str(scene_path("head_neck_physio.xml"))), STILL)
    assert any("unstable equilibrium" in str(w.message) for w in caught if issubclass(w.category, RangeWarning))
    assert any("unstable equilibrium" in w for w in r.warnings)


def test_a_singular_jacobian_is_a_convergence_error_naming_the_iteration(monkeypatch):
    import mjjoint.impact.start as start
    from mjjoint.errors import ConvergenceError

    monkeypatch.setattr(start, "_jacobian", lambda net, q, free: np.zeros((free.size, free.size)))
    scene = Scene(str(scene_path("head_neck.xml")))
    with pytest.raises(ConvergenceError, match=r"Newton iteration 1 .*singular"):
        ImpactCase(scene, STILL)


def _options(m) -> dict:
    return {"timestep": m.opt.timestep, "integrator": m.opt.integrator, "tolerance": m.opt.tolerance,
            "disableflags": m.opt.disableflags, "eq_solref": m.eq_solref.copy(),
            "tendon_solref_lim": m.tendon_solref_lim.copy()}


def _same(a: dict, b: dict) -> bool:
    return all(np.array_equal(a[k], b[k]) for k in a)


def test_a_run_leaves_the_callers_model_options_as_they_were(monkeypatch):
    """ImpactCase sets the time step, the integrator, the solver tolerance and the facet solref; after the run (or
    a failed start) the scene's model options are the caller's again."""
    import mjjoint.impact.start as start

    scene = Scene(str(scene_path("head_neck.xml")))
    scene.model.opt.timestep, scene.model.opt.integrator = 2e-3, 0
    before = _options(scene.model)
    case = ImpactCase(scene, STILL, timestep=1e-5)
    assert scene.model.opt.tolerance != before["tolerance"] and not _same(_options(scene.model), before)
    case.result(0.0)
    assert _same(_options(scene.model), before)
    run_impact(scene, STILL, timestep=1e-5)
    assert _same(_options(scene.model), before)
    monkeypatch.setattr(start, "_jacobian", lambda net, q, free: np.zeros((free.size, free.size)))
    with pytest.raises(start.ConvergenceError):
        ImpactCase(scene, STILL)
    assert _same(_options(scene.model), before)


def test_where_newton_from_home_does_not_converge_the_start_is_continued_from_home(monkeypatch):
    """Newton's method from home reaches the physiological neck's rest in 7 iterations; allowed 5, it stops short
    (max |M q̈| 7.4 N) and the continuation from home (docs/CHAIN.md §9) finds the same rest state (measured 7e-15
    apart). Without the continuation the start fails, saying how. (The pll variant of the neck before its capsules
    needed it with the full 30 iterations: its residual jumped between 30 and 9e4 N.)"""
    import functools

    import mjjoint.impact.run as run
    import mjjoint.impact.start as start
    from mjjoint.errors import ConvergenceError

    rest, _ = _start("head_neck_physio.xml", 1e-5)
    monkeypatch.setattr(run, "solve_static_start", functools.partial(start.solve_static_start, max_iter=5))
    q, case = _start("head_neck_physio.xml", 1e-5)
    assert case.start_residual < 1e-6 and np.max(np.abs(q - rest)) < 1e-10
    monkeypatch.setattr(start, "_continued", lambda *args: None)
    with pytest.raises(ConvergenceError, match=r"after 5 Newton iterations, nor by continuation from home"):
        _start("head_neck_physio.xml", 1e-5)
