"""The analytic Jacobian of the full system (MODEL.md §7) against complex-step differences.

The complex step ``Im r(z + i h e_k) / h`` with h = 1e-30 is exact to rounding, so each
column of the analytic Jacobian must agree to ≤ 1e-12 of that column's norm.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from mjjoint_reference import Loads, SolverModel, load_joint, load_loads, solve_history
from mjjoint_reference.quasistatic.full import FullSystem
from mjjoint_reference.quasistatic.step import StepInput
from tests.helpers import DATA

JOINT = DATA / "c7t1_paper.json"
RAMP = DATA / "loads_ramp.csv"
H = 1e-30
TOL = 1e-12


def _osculating_circle(a: float, x0: float) -> dict:
    """The osculating circle of y = a x² at x0 (a < 0: centre below the curve, upper branch)."""
    s, k = 2.0 * a * x0, 2.0 * a
    w = 1.0 + s * s
    return {"type": "circle", "center": [x0 - s * w / k, a * x0 * x0 + w / k], "radius": w**1.5 / abs(k),
            "branch": "upper"}


def _joint_dict(facets: str) -> dict:
    raw = json.loads(JOINT.read_text(encoding="utf-8"))
    if facets == "circle":
        x23, x32 = raw["initial"]["x23"], raw["initial"]["x32"]
        raw["facets"] = {"t1": _osculating_circle(raw["facets"]["t1"]["coeffs"][2], x23),
                         "c7": _osculating_circle(raw["facets"]["c7"]["coeffs"][2], x32)}
    elif facets == "cubic":
        # A polynomial with more terms; x32_0 re-solved so that the initial tangency stays exact.
        raw["facets"]["t1"]["coeffs"] = [0.01, 0.05, -0.6, 0.3]
        raw["facets"]["c7"]["coeffs"] = [0.0, 0.05, -0.3]
        x23 = raw["initial"]["x23"]
        s1 = 0.05 - 1.2 * x23 + 0.9 * x23 * x23
        raw["initial"]["x32"] = (s1 - 0.05) / -0.6
    return raw


def _complex_step_error(system: FullSystem, z, step: StepInput) -> float:
    r, J, _ = system.evaluate(z, step)
    assert np.all(np.isfinite(J))
    Jc = np.empty_like(J)
    for k in range(z.size):
        zc = z.astype(complex)
        zc[k] += 1j * H
        rc, Jnone, _ = system.evaluate(zc, step, jacobian=False)
        assert Jnone is None
        np.testing.assert_allclose(rc.real, r, rtol=0, atol=1e-12 * (np.abs(r).max() + 1.0))
        Jc[:, k] = rc.imag / H
    norms = np.linalg.norm(Jc, axis=0)
    assert np.all(norms > 0.0)  # every unknown enters some row
    return float((np.linalg.norm(J - Jc, axis=0) / norms).max())


def _states(joint, facets_ok_for_history=True):
    """(z, StepInput) pairs: the initial state, a mid-ramp state with the implicit velocity
    (w = 1/dt, nonzero x_prev), and a non-equilibrium state near it."""
    lo = load_loads(RAMP, joint.units)
    model = SolverModel(joint, lo.row(0))
    m = model.law.a.shape[0]
    zero = np.zeros(m)
    out = [(model, model.z0, StepInput(lo.row(0), 0.0, zero, zero))]
    sub = Loads.from_arrays(lo.t[:26], lo.F13[:26], lo.F23[:26], lo.M3[:26])
    h = solve_history(joint, sub, model=model)
    assert h.ok, h.failure
    k = 25
    x_prev = np.asarray(h.steps[k - 1].law["x"])
    assert np.abs(x_prev).min() > 0.0
    w = 1.0 / (lo.t[k] - lo.t[k - 1])
    step = StepInput(lo.row(k), w, x_prev, zero)
    z = h.steps[k].z
    out.append((model, z, step))
    rng = np.random.default_rng(7)
    out.append((model, z * (1.0 + 1e-3 * rng.standard_normal(z.size)), step))
    return out


def _away_from_kinks(model, z, step):
    """With slack on, no channel may sit within the complex step's reach of a switch."""
    if not model.joint.slack:
        return
    _, _, aux = FullSystem(model).evaluate(z, step, jacobian=False)
    x = np.asarray(aux["x"])
    law = model.law
    assert np.abs(x - law.x_off).min() > 1e-8
    assert np.abs(x - law.zone_lo).min() > 1e-8


@pytest.mark.parametrize("element_model", ["component", "axial"])
@pytest.mark.parametrize("trig", ["exact", "small_angle"])
@pytest.mark.parametrize(("form", "slack"), [("x_xdot", False), ("dissipative", True), ("off", False)])
def test_jacobian_matches_complex_step(element_model, trig, form, slack):
    opts = {"element_model": element_model, "trig": trig, "slack": slack}
    if form == "off":
        opts["velocity_enabled"] = False
    else:
        opts["velocity_form"] = form
    joint = load_joint(JOINT).with_options(**opts)
    for model, z, step in _states(joint):
        _away_from_kinks(model, z, step)
        err = _complex_step_error(FullSystem(model), z, step)
        assert err <= TOL, (err, step.w)


@pytest.mark.parametrize("facets", ["circle", "cubic"])
@pytest.mark.parametrize(("element_model", "trig"), [("component", "exact"), ("axial", "small_angle")])
def test_jacobian_matches_complex_step_other_facets(facets, element_model, trig):
    joint = load_joint(_joint_dict(facets)).with_options(element_model=element_model, trig=trig,
                                                         velocity_form="x_xdot")
    for model, z, step in _states(joint):
        err = _complex_step_error(FullSystem(model), z, step)
        assert err <= TOL, err


def test_velocity_weight_enters_the_jacobian():
    """Sanity of the check itself: with w = 1/dt the law rows depend on w (x_xdot form)."""
    joint = load_joint(JOINT).with_options(velocity_form="x_xdot")
    (model, z, _), (_, _, step), _ = _states(joint)
    system = FullSystem(model)
    static = StepInput(step.loads, 0.0, step.x_prev, step.v0)
    J_w = system.evaluate(z, step)[1]
    J_0 = system.evaluate(z, static)[1]
    assert np.abs(J_w - J_0).max() > 1.0
