"""The rigid facets' accelerations and forces at a MuJoCo state (mjjoint/engine/exact_facets.py, MODEL.md §17.4)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from mjjoint.engine.exact_facets import exact_facet_accelerations, exact_outputs, facet_rows
from mjjoint.engine.scene import Scene
from mjjoint.impact.pulse import read_pulse
from mjjoint.impact.run import ImpactCase
from mjjoint.resources import scene_path

GENTLE = ("# units: t=ms ax=g az=g theta=deg\nt,ax,az,theta\n0,0,0,0\n2,-2,0.5,0.1\n4,-4,1,0.4\n6,-4,1,0.9\n"
          "8,-3,1,1.5\n")


@pytest.fixture(scope="module")
def moving(tmp_path_factory):
    """The physiological neck 4 ms into the gentle pulse (RK4, 1e-5 s; solref 2·dt): a state with J̇q̇ ≈ 1 m/s²."""
    path = tmp_path_factory.mktemp("pulse") / "gentle.csv"
    path.write_text(GENTLE)
    scene = Scene(str(scene_path("head_neck_physio.xml")))
    case = ImpactCase(scene, read_pulse(path), timestep=1e-5)
    case.arm()
    mujoco.mj_step(scene.model, scene.data, 400)
    mujoco.mj_forward(scene.model, scene.data)
    yield scene
    case.arm(False)
    case.restore()


def test_the_solution_is_the_rigid_constraint_s(moving):
    """``M q̈ = f + Jᵀλ`` and ``J q̈ + J̇q̇ = 0`` at the state, every facet row solved."""
    m, d = moving.model, moving.data
    exact = exact_facet_accelerations(m, d)
    rows = facet_rows(m, d)
    assert rows.size == len(moving.levels) == exact.force.size
    J = d.efc_J.reshape(d.nefc, m.nv)[rows]
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    terms = M @ exact.qacc, d.qfrc_smooth, J.T @ exact.force  # per dof (T1's driven ones: armature 1e8 x accel)
    scale = np.abs(terms[0]) + np.abs(terms[1]) + np.abs(terms[2])
    assert np.all(np.abs(terms[0] - terms[1] - terms[2]) <= 1e-10 * scale)
    gap_acceleration = J @ exact.qacc + exact.jdot
    assert np.max(np.abs(exact.jdot)) > 0.1  # the neck moves: the term matters
    assert np.max(np.abs(gap_acceleration)) < 1e-9 * np.max(np.abs(exact.jdot))
    assert np.max(np.abs(J @ d.qacc + exact.jdot)) > 1e-4  # MuJoCo's own: the soft gap accelerates


def test_mujoco_s_own_forces_at_a_step_s_end_miss_the_rigid_ones_by_a_fraction_of_jdot(moving):
    """At the step's end MuJoCo's soft facet forces miss the rigid ones by ≈ 0.3 % of the force that J̇q̇ needs
    (Runge–Kutta's stages with solref 2·dt, MODEL.md §17.4): beyond 1e-4 of it, below 1 %."""
    m, d = moving.model, moving.data
    exact = exact_facet_accelerations(m, d)
    rows = exact.rows
    J = d.efc_J.reshape(d.nefc, m.nv)[rows]
    minv_jt = np.empty((rows.size, m.nv))
    mujoco.mj_solveM(m, d, minv_jt, np.ascontiguousarray(J))
    jdot_force = np.linalg.solve(J @ minv_jt.T, exact.jdot)  # A⁻¹ J̇q̇: the force the term needs
    miss = d.efc_force[rows] - exact.force
    assert 1e-4 < np.max(np.abs(miss)) / np.max(np.abs(jdot_force)) < 1e-2


def test_outputs_inside_are_the_rigid_ones_and_mujoco_s_come_back_after(moving):
    m, d = moving.model, moving.data
    before = d.qacc.copy(), d.efc_force.copy(), d.qfrc_constraint.copy(), d.qpos.copy(), d.qvel.copy()
    with exact_outputs(m, d) as exact:
        assert np.array_equal(d.qacc, exact.qacc)
        assert np.array_equal(d.efc_force[exact.rows], exact.force)
        f8 = moving.level_states().F8
    assert np.allclose(np.abs(f8), np.abs(exact.force), rtol=1e-12)  # F8: the rigid multiplier
    for saved, now in zip(before, (d.qacc, d.efc_force, d.qfrc_constraint, d.qpos, d.qvel), strict=True):
        assert np.array_equal(saved, now)
