"""The section 5.1 initial state and reference vectors (MODEL.md §8, §12).

Expected numbers are MODEL.md's printed tables (§8 t = 0 law deflections; §12 achieved
values) and the paper's Tables 5.1/5.2, never the solver's own output.
"""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest

from mjjoint_reference import Loads, SolverModel, load_joint, load_loads, solve_history
from mjjoint_reference.quasistatic.full import FullSystem
from mjjoint_reference.quasistatic.reduced import ReducedSystem
from mjjoint_reference.quasistatic.step import StepInput
from tests.helpers import DATA

JOINTS = {"m22": DATA / "c7t1_paper.json", "m35": DATA / "c7t1_paper_m35.json"}
RAMP = DATA / "loads_ramp.csv"
ROW0 = (0.0, -12.0, 8.0)

# MODEL.md §12 "Achieved section 5.1 values", and the paper's Tables 5.1 (-22°) / 5.2 (-35°).
ACHIEVED = {"m22": {"F3": 9.3009, "F4": 11.0543, "F8": 6.8591, "M2": -13.4969},
            "m35": {"F3": 7.5247, "F4": 14.4281, "F8": 6.1958, "M2": -13.4969}}
PAPER = {"m22": {"F3": 9.257, "F4": 11.003, "F8": 6.843, "M2": 13.495},
         "m35": {"F3": 7.531, "F4": 14.44, "F8": 6.2, "M2": 13.505}}

# MODEL.md §8: t = 0 law deflections, -22°, inches (component x, y; axial).
DEFLECTIONS = {3: (0.00858, 0.01172, 0.01279), 4: (0.01053, 0.01243, 0.01409),
               5: (0.00049, 0.00324, 0.00449), 6: (-0.00424, -0.00329, -0.00229),
               7: (-0.00548, -0.00583, -0.00482)}


def _static(joint):
    return solve_history(joint, Loads.from_arrays([0.0], [ROW0[0]], [ROW0[1]], [ROW0[2]]))


def _section_5_1_values(cols):
    return {"F3": cols["f3_mag"][0], "F4": cols["f4_mag"][0], "F8": cols["F8"][0], "M2": cols["M2"][0]}


def test_loads_row_0_is_the_section_5_1_load():
    assert load_loads(RAMP, "lb-in-s").row(0) == ROW0


@pytest.mark.parametrize("joint", ["m22", "m35"])
@pytest.mark.parametrize("element_model", ["component", "axial"])
@pytest.mark.parametrize("solver", ["full", "reduced"])
def test_section_5_1_state_reproduces_the_calibration(joint, element_model, solver):
    j = load_joint(JOINTS[joint]).with_options(element_model=element_model)
    h = solve_history(j, Loads.from_arrays([0.0], [ROW0[0]], [ROW0[1]], [ROW0[2]]), solver)
    assert h.ok, h.failure
    c = h.columns
    got = _section_5_1_values(c)
    for key, value in ACHIEVED[joint].items():
        assert got[key] == pytest.approx(value, rel=1e-4), key
    # Tables 5.1/5.2 within 0.5 % (the sign of M2 in Table 5.2 is a misprint, MODEL.md §12).
    for key, value in PAPER[joint].items():
        assert abs(got[key]) == pytest.approx(value, rel=5e-3), key
    assert c["gamma"][0] == pytest.approx(0.0, abs=1e-12)
    # The x-ray contact is kept: the static Newton solve returns the section 5.1 state itself.
    assert c["x23"][0] == pytest.approx(j.x23_0, abs=1e-12)
    assert c["x32"][0] == pytest.approx(j.x32_0, abs=1e-12)
    # Preloads of 5 lb along the tension elements (§8.2).
    for eid in (5, 6, 7):
        assert c[f"f{eid}_mag"][0] == pytest.approx(5.0, rel=1e-9)


@pytest.mark.parametrize("element_model", ["component", "axial"])
def test_t0_law_deflections_match_model_table(element_model):
    c = _static(load_joint(JOINTS["m22"]).with_options(element_model=element_model)).columns
    for eid, (dx, dy, dax) in DEFLECTIONS.items():
        if element_model == "component":
            assert c[f"del{eid}_x"][0] == pytest.approx(dx, abs=6e-6), eid
            assert c[f"del{eid}_y"][0] == pytest.approx(dy, abs=6e-6), eid
        else:
            assert c[f"del{eid}"][0] == pytest.approx(dax, abs=6e-6), eid


@pytest.mark.parametrize("element_model", ["component", "axial"])
@pytest.mark.parametrize("trig", ["exact", "small_angle"])
def test_step_0_newton_from_perturbed_guesses_returns_section_5_1(element_model, trig):
    j = load_joint(JOINTS["m22"]).with_options(element_model=element_model, trig=trig)
    model = SolverModel(j, ROW0)
    m = model.law.a.shape[0]
    step = StepInput(ROW0, 0.0, np.zeros(m), np.zeros(m))
    full, reduced = FullSystem(model), ReducedSystem(model)
    z0 = model.z0
    r0, _, _ = full.evaluate(z0, step, jacobian=False)
    assert np.abs(r0).max() <= 1e-9  # z0 is an exact solution at t = 0
    lay = model.layout
    rng = np.random.default_rng(3)
    for size in (1e-3, 1e-2, 5e-2):
        guess = z0 * (1.0 + size * rng.standard_normal(z0.size))
        guess[lay.X23] += size * 0.1
        guess[lay.X32] -= size * 0.1
        guess[lay.GAMMA] += size * 0.05
        z, record, _, _ = full.solve(guess, step)
        assert record.converged, record.reason
        np.testing.assert_allclose(z, z0, rtol=1e-9, atol=1e-11)
        q, rrec = reduced.solve(reduced.q_from_z(guess), step)
        assert rrec.converged, rrec.reason
        zr, _ = reduced.state(q, step)
        np.testing.assert_allclose(zr, z0, rtol=1e-8, atol=1e-10)


def _explicit(raw: dict, reference) -> dict:
    out = copy.deepcopy(raw)
    out["initial"]["reference"] = "explicit"
    for k, e in enumerate(out["elements"]):
        e["reference"] = reference(k) if callable(reference) else reference
    return out


@pytest.mark.slow
@pytest.mark.parametrize("element_model", ["component", "axial"])
def test_explicit_zero_deflection_reading_converges_to_a_static_state(element_model):
    raw = json.loads(JOINTS["m22"].read_text(encoding="utf-8"))
    j = load_joint(_explicit(raw, "zero_deflection")).with_options(element_model=element_model)
    assert j.reference_mode == "explicit"
    model = SolverModel(j, ROW0)
    # Zero deflection: the reference vectors are the x-ray element vectors.
    geo = model.geometry(j.x23_0, j.x32_0, j.gamma_0)
    np.testing.assert_allclose(model.I, geo.R, rtol=0, atol=1e-15)
    for solver in ("full", "reduced"):
        h = solve_history(j, load_loads(RAMP, j.units), solver, model=model)
        if solver == "full":
            full_cols = h.columns
        assert h.ok, h.failure
    c = h.columns
    assert c["converged"][0] == 1.0
    # A static state under the t = 0 loads: global balance, and the full residual closes.
    assert c["F12"][0] == pytest.approx(-ROW0[0], abs=1e-9)
    assert c["F22"][0] == pytest.approx(-ROW0[1], abs=1e-9)
    m = model.law.a.shape[0]
    r, _, _ = FullSystem(model).evaluate(h.steps[0].z, StepInput(ROW0, 0.0, np.zeros(m), np.zeros(m)),
                                         jacobian=False)
    assert np.abs(r).max() <= 1e-9
    # It is a different state from section 5.1 (the x-ray state is only the guess).
    assert abs(c["gamma"][0]) > 1e-4
    for name in ("gamma", "x23", "x32", "F8", "M2"):
        assert full_cols[name][-1] == pytest.approx(c[name][-1], rel=1e-8, abs=1e-12), name


@pytest.mark.parametrize("element_model", ["component", "axial"])
def test_explicit_reference_equal_to_section_5_1_gives_the_same_state(element_model):
    """``{"I": ..}``, ``{"d0": ..}`` (and ``{"L0": ..}``, axial) equal to the section 5.1 reference
    reproduce that state."""
    raw = json.loads(JOINTS["m22"].read_text(encoding="utf-8"))
    base = SolverModel(load_joint(raw).with_options(element_model=element_model), ROW0)
    geo = base.geometry(base.joint.x23_0, base.joint.x32_0, 0.0)
    d0 = geo.R - base.I
    target = _static(base.joint).columns
    references = [lambda k: {"I": [float(v) for v in base.I[k]]},
                  lambda k: {"d0": [float(v) for v in d0[k]]}]
    if element_model == "axial":
        references.append(lambda k: {"L0": float(base.L0[k])})
    for reference in references:
        j = load_joint(_explicit(raw, reference)).with_options(element_model=element_model)
        c = _static(j).columns
        for name in ("gamma", "x23", "x32", "F8", "M2", "f3_mag", "f4_mag", "f7_mag"):
            assert c[name][0] == pytest.approx(target[name][0], rel=1e-8, abs=1e-12), name
