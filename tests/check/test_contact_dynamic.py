"""Facets that open and close in the single joint's and the chains' dynamic runs (``--facet contact``): the engine
(each facet held closed by its equality or open on its gap limit, switched between MuJoCo's steps,
mjjoint/engine/facet_switch.py) against the unilateral dynamic reference with the same follower (events at F8 = 0 and
gap = 0, inelastic closing; docs/MODEL.md §17.1–§17.3, docs/VALIDATION.md §8).

The load history: the scene's start loads, a flexion moment ramped up by ``PEAK`` over 40 ms, held 10 ms, ramped
down over 40 ms and held 20 ms (rows every ms): the facets open on the way up and close on the way down.
"""

from __future__ import annotations

from dataclasses import replace

import mujoco
import numpy as np
import pytest

from mjjoint import units
from mjjoint.check.compare import BOUNDS, EVENT_WINDOW_S, compare
from mjjoint.engine.scene import Scene
from mjjoint.scene.configure import Options
from mjjoint.validation.segment import neutral_loads
from tests.helpers import ASSETS, CIRCLE, DEFAULT

PHYSIO = str(ASSETS / "c7t1_physio.xml")
ALPHA35 = str(ASSETS / "c7t1_alpha35.xml")


def flexion_history(start: tuple[float, float, float], peak: float, duration: float = 0.110) -> np.ndarray:
    """The module docstring's history [SI] from the loads ``start`` (rows every ms; ``duration`` < 110 ms: every phase
    shortened in proportion)."""
    f13, f23, m0 = start
    t = np.arange(0.0, duration + 1e-12, 1e-3)
    m3 = m0 + np.interp(t, np.array([0.0, 0.040, 0.050, 0.090]) * duration / 0.110, [0.0, peak, peak, 0.0])
    return np.column_stack([t, np.full_like(t, f13), np.full_like(t, f23), m3])


def _run(path: str, peak: float, model: str, velocity: bool, timestep: float = 5e-6):
    """The single joint ``path`` (the physiological one from its neutral loads) in the flexion history."""
    scene = Scene(path)
    start = neutral_loads(units.SI) if path == PHYSIO else scene.loads0
    options = replace(Options.of(scene.joint), element_model=model, velocity_enabled=velocity)
    return compare(path, flexion_history(start, peak), mode="dynamic", facet="contact", options=options,
                   timestep=timestep)


def test_the_gap_slide_armature_is_compiled_into_the_constants():
    """In contact mode the gap slide h carries one slide's armature (not the closed mode's 100): the constants MuJoCo
    derives from the mass matrix at qpos0 (the constraint rows' softness scaling) are those a compile with that
    armature gives (they were the compiled 100 slides' before, ``dof_invweight0`` of h 69 times too small)."""
    spec = mujoco.MjSpec.from_file(DEFAULT)
    spec.joint("facet_h").armature = spec.joint("facet_x23").armature
    compiled = spec.compile()
    scene = Scene(DEFAULT, facet="contact")
    h = scene.model.jnt_dofadr[scene.model.joint("facet_h").id]
    assert scene.model.dof_armature[h] == compiled.dof_armature[h]
    for name in ("dof_invweight0", "dof_M0", "body_invweight0", "tendon_invweight0"):
        np.testing.assert_allclose(getattr(scene.model, name), getattr(compiled, name), rtol=1e-12, err_msg=name)
    equality = Scene(DEFAULT)  # held closed: the shipped scene's constants, untouched
    assert equality.model.dof_invweight0[h] == mujoco.MjModel.from_xml_path(DEFAULT).dof_invweight0[h]


def _events(c, key: str) -> list[tuple[int, str]]:
    return [(e["level"], e["kind"]) for e in c.settings[key]]


def _check(c, bound: float, timestep: float = 5e-6) -> None:
    """Every quantity within ``bound`` of range over the run; the engine switches as the reference does, each
    switch within 40 steps of the reference's event (at the end of the step after it, but a closing that follows a
    grazing one, which opened again at once, may come early: the overlap of that step is left in the gap)."""
    assert c.settings["facet_events"], "the history must open the facets"
    assert _events(c, "engine_facet_events") == _events(c, "facet_events")
    for mine, theirs in zip(c.settings["engine_facet_events"], c.settings["facet_events"], strict=True):
        assert abs(mine["t"] - theirs["t"]) < 40 * timestep, (mine, theirs)
    assert c.passed, {k: q["max_rel"] for k, q in c.quantities.items() if not q["pass"]}
    assert all(q["bound"] == bound for q in c.quantities.values())
    assert max(q["max_rel"] for q in c.quantities.values()) <= bound
    assert c.settings["event_window_s"] == EVENT_WINDOW_S


@pytest.mark.slow
@pytest.mark.parametrize(("path", "velocity"), [(DEFAULT, False), (ALPHA35, True)])
def test_polynomial_facets_that_open_and_close_within_1e_3(path, velocity):
    """The paper's joint and the 35° one, flexion +3.5 N m: the facets open at 15–17 ms and close at 72–74 ms (the
    paper's joint without the velocity term closes, pulls at once after the inelastic impact and closes again 1.2 ms
    later). Measured at RK4 and 5e-6 s: 1.6e-4 and 1.5e-4 of range (docs/VALIDATION.md §8)."""
    _check(_run(path, 3.5, "component", velocity), BOUNDS["dynamic_polynomial_contact"])


@pytest.mark.slow
def test_the_physiological_joint_opens_twice_within_1e_3():
    """The physiological joint from its neutral loads, flexion +2 N m (it opens quasi-statically from 1.25 N m): the
    facets open, close, open again and close on the way down."""
    c = _run(PHYSIO, 2.0, "component", True)
    assert sum(e["kind"] == "opens" for e in c.settings["facet_events"]) >= 2
    _check(c, BOUNDS["dynamic_polynomial_contact"])


@pytest.mark.slow
def test_circular_facets_that_open_and_close_within_1e_4():
    """The circular-arc scene: two grazing closings (each pulls at once after the inelastic impact) before the
    facets close; every quantity within 1e-4 of range at 5e-6 s (measured 1.3e-5, F8; 1.1e-4 while a closing was
    located to one step instead of a 16th of one, docs/VALIDATION.md §8)."""
    _check(_run(CIRCLE, 3.5, "component", False), BOUNDS["dynamic_circle"])


@pytest.mark.slow
def test_a_two_level_chain_whose_facets_open_and_close_within_1e_3(tmp_path):
    """The shipped chain's two lowest levels (parabolic facets, each with its follower), the flexion history on the
    top vertebra in 66 ms: both levels open and close. Measured (docs/VALIDATION.md §8): L2.F8 1.2e-4."""
    from tests.engine.test_chain import DESCRIPTION, LOADS0, _chain_loads, _scene

    path = str(_scene(DESCRIPTION, tmp_path / "two.xml", levels=2))
    scene = Scene(path)
    c = compare(path, _chain_loads(flexion_history(tuple(LOADS0), 3.5, duration=0.066), 2), mode="dynamic",
                facet="contact", options=replace(scene.options, velocity_enabled=True))
    assert {e["level"] for e in c.settings["facet_events"]} == {1, 2}
    _check(c, BOUNDS["dynamic_polynomial_contact"])
