"""The compiled quasi-static residual against MuJoCo's Python bindings, and the Newton variants."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from mjjoint.engine import quasistatic
from mjjoint.engine.scene import Scene
from mjjoint.model.loads import read_loads
from mjjoint.resources import scene_path


@pytest.fixture(scope="module", params=["equality", "contact"])
def problem(request):
    scene = Scene(str(scene_path("c7t1_circle.xml")), facet=request.param)
    scene.reset()
    yield quasistatic._Problem(scene)


def _python_residual(problem, q, loads, lam, closed):
    """The residual from the bindings: position stage, loads by ``Scene.load_force``, rows from efc_J/ten_J."""
    m, d, sc = problem.m, problem.d, problem.scene
    d.qpos[problem.free] = q
    for f in (mujoco.mj_kinematics, mujoco.mj_comPos, mujoco.mj_tendon, mujoco.mj_transmission,
              mujoco.mj_makeConstraint, mujoco.mj_passive, mujoco.mj_fwdActuation):
        f(m, d)
    rows = [d.efc_J.reshape(d.nefc, m.nv)[problem.eq_rows]]
    pos = [d.efc_pos[problem.eq_rows]]
    for k in np.flatnonzero(closed):
        lv = sc.levels[k]
        row = np.zeros(m.nv)
        adr = m.ten_J_rowadr[lv.gap]
        cols = m.ten_J_colind[adr:adr + m.ten_J_rownnz[lv.gap]]
        row[cols] = -lv.gap_side * d.ten_J[adr:adr + len(cols)]
        rows.append(row[None])
        pos.append([lv.gap_side * (lv.gap_target - d.ten_length[lv.gap])])
    jac = np.vstack(rows)
    force = d.qfrc_passive + d.qfrc_actuator + sc.load_force(loads) + jac.T @ lam
    return np.concatenate([force[problem.free], np.concatenate(pos)]), jac


def test_compiled_residual_equals_the_bindings(problem):
    rng = np.random.default_rng(3)
    loads, _ = read_loads(None)
    closed = np.ones(problem.n_levels if problem.contact else 0, dtype=bool)
    q0 = problem.d.qpos[problem.free].copy()
    for _ in range(3):
        q = q0 + 1e-4 * rng.standard_normal(problem.n)
        lam = 10.0 * rng.standard_normal(len(problem.eq_rows) + int(closed.sum()))
        mine, jac = problem.evaluate(q, loads[5, 1:], lam, closed)
        ref, ref_jac = _python_residual(problem, q, loads[5, 1:], lam, closed)
        scale = np.abs(ref).max()
        assert np.abs(mine - ref).max() <= 1e-13 * scale
        assert np.array_equal(jac, ref_jac)


def test_compiled_differences_are_residual_differences(problem):
    loads, _ = read_loads(None)
    closed = np.ones(problem.n_levels if problem.contact else 0, dtype=bool)
    q = problem.d.qpos[problem.free].copy()
    lam = np.full(len(problem.eq_rows) + int(closed.sum()), 3.0)
    base, _ = problem.evaluate(q, loads[2, 1:], lam, closed)
    dirs = 1e-6 * np.eye(problem.n)[:3]
    diff = problem.kernel.differences(q, lam, base, dirs, 1e-6)
    for g, dq in enumerate(dirs):
        plus, _ = problem.evaluate(q + dq, loads[2, 1:], lam, closed)
        assert np.array_equal(diff[g], (plus - base) * (1.0 / 1e-6))


def test_kernel_refuses_a_stale_row_layout(problem):
    with pytest.raises(ValueError, match="base must be the residual"):
        problem.kernel.differences(problem.d.qpos[problem.free], np.zeros(len(problem.eq_rows)), np.zeros(2),
                                   np.zeros((1, problem.n)), 1e-6)


def test_kept_factors_give_the_fresh_newton_solution(monkeypatch):
    """Newton factors kept across iterations and load steps change the path, not the solution."""
    scene = Scene(str(scene_path("c7t1.xml")))
    loads, _ = read_loads(None)
    kept = quasistatic.solve_history(scene, loads[:30])
    monkeypatch.setattr(quasistatic, "_REUSE_RATE", 0.0)  # a fresh Jacobian whenever one is kept
    fresh = quasistatic.solve_history(scene, loads[:30])
    assert kept.columns["converged"].all() and fresh.columns["converged"].all()
    assert kept.columns["iterations"].sum() != fresh.columns["iterations"].sum()
    for name in ("gamma", "x23", "x32", "F8", "f3_mag", "f7_mag"):
        ref = fresh.columns[name]
        assert np.abs(kept.columns[name] - ref).max() <= 1e-11 * np.abs(ref).max(), name
