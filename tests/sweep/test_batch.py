"""The reference's vectorised batch (``mjjoint_reference.batch.batch``) against the one-case solver.

Every case of a batch must agree with :func:`mjjoint_reference.solve_history` (full solver) to
≤ 1e-9 relative (DESIGN.md §5's deviation) on every output column; the section 5.1 preparation
must match :class:`SolverModel`; the analytic Jacobian must match the complex step; a failing
case must not disturb the others.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from mjjoint.resources import data_path
from mjjoint.scene.facets import osculating_joint
from mjjoint.sweep.ops import facet_angle, load_scale, set_path, table_4_1_constants
from mjjoint_reference import Loads, compare_histories, load_loads, parse_joint, solve_history
from mjjoint_reference.batch.batch import BatchModel, solve_batch
from mjjoint_reference.joint.model import SolverModel

BASE = json.loads(data_path("c7t1_paper.json").read_text(encoding="utf-8"))
_L = load_loads(data_path("loads_ramp.csv"))
RAMP = np.column_stack([_L.t, _L.F13, _L.F23, _L.M3])[:41]  # 40 steps keep the test fast
PLL_A5 = "elements.posterior_longitudinal_ligament.constants[4]"


def _variants(base: dict) -> list[tuple[dict, np.ndarray]]:
    """Cases of one topology: every numeric thing a sweep changes, changed."""
    # the lagged velocity needs dt > 3 ms on this joint (MODEL.md §9)
    ramp = RAMP[::2] if base["velocity"]["scheme"] == "lagged" else RAMP
    return [(base, ramp), (facet_angle(base, -15.0), ramp), (facet_angle(base, -45.0), load_scale(ramp, 1.4)),
            (set_path(base, PLL_A5, 150.0), load_scale(ramp, 0.5)),
            (table_4_1_constants(base, "185/173"), ramp),
            (set_path(base, "elements.anterior_longitudinal_ligament.c7_point[0]", -0.86), ramp)]


def _options(**changes) -> dict:
    out = json.loads(json.dumps(BASE))
    for key, value in changes.items():
        if key in ("form", "enabled", "scheme"):
            out["velocity"][key] = value
        else:
            out[key] = value
    return out


TOPOLOGIES = {
    "component": _options(),
    "axial": _options(element_model="axial"),
    "small_angle": _options(trig="small_angle"),
    "no_velocity": _options(enabled=False),
    "slack": _options(slack=True),
    "lagged": _options(scheme="lagged"),
    "circles": osculating_joint(_options()),
}


def _solve(cases):
    joints = [parse_joint(j) for j, _ in cases]
    tables = np.array([t for _, t in cases])
    model = BatchModel(joints, tables[:, 0, 1:])
    return joints, tables, model, solve_batch(model, tables[0, :, 0], tables[:, :, 1:])


@pytest.mark.slow
@pytest.mark.parametrize("name", list(TOPOLOGIES))
def test_batch_agrees_with_single_case_solver(name):
    joints, tables, _, batch = _solve(_variants(TOPOLOGIES[name]))
    for b, (joint, table) in enumerate(zip(joints, tables, strict=True)):
        single = solve_history(joint, Loads.from_arrays(*table.T))
        assert single.ok and batch.failure[b] is None
        deviation = compare_histories(batch.columns(b), single.columns)
        assert len(deviation) > 20
        worst = max(deviation, key=lambda c: deviation[c][1])
        assert deviation[worst][1] <= 1e-9, (name, b, worst, deviation[worst])


def test_preparation_matches_solver_model():
    joints, tables, model, _ = _solve(_variants(BASE))
    for b, joint in enumerate(joints):
        single = SolverModel(joint, tuple(tables[b, 0, 1:]))
        np.testing.assert_allclose(model.I[b], single.I, rtol=1e-12, atol=1e-15)
        np.testing.assert_array_equal(model.u[b], single.u)
        lay = single.layout
        np.testing.assert_allclose(model.q0[b], single.z0[[lay.X23, lay.X32, lay.F8]], rtol=1e-12)


@pytest.mark.parametrize("name", ["component", "axial", "small_angle"])
def test_analytic_jacobian_matches_complex_step(name):
    joints = [parse_joint(j) for j, _ in _variants(TOPOLOGIES[name])]
    model = BatchModel(joints, np.tile(RAMP[0, 1:], (len(joints), 1)))
    q = model.q0 * (1.0 + 1e-3 * np.arange(1, 4))
    x_prev = np.zeros((model.B, model.m))
    _, _, J, _ = model.evaluate(q, np.tile(RAMP[5, 1:], (model.B, 1)), 500.0, x_prev, x_prev)
    Jc = model.complex_step_jacobian(q, np.tile(RAMP[5, 1:], (model.B, 1)), 500.0, x_prev, x_prev)
    np.testing.assert_allclose(J, Jc, rtol=1e-9, atol=1e-9 * np.abs(Jc).max())


def test_failing_cases_are_recorded_and_do_not_disturb_the_others():
    bad_preload = set_path(BASE, "elements.anterior_longitudinal_ligament.initial_force", 5000.0)
    cases = [(BASE, RAMP), (bad_preload, RAMP), (BASE, load_scale(RAMP, 60.0))]
    joints, tables, _, batch = _solve(cases)
    assert batch.failure[0] is None
    assert "initial force" in batch.failure[1]
    assert batch.failure[2] is not None and "did not converge" in batch.failure[2]
    alone = solve_batch(BatchModel(joints[:1], tables[:1, 0, 1:]), tables[0, :, 0], tables[:1, :, 1:])
    np.testing.assert_array_equal(alone.gamma[0], batch.gamma[0])
