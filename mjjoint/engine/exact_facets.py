"""The bilateral facets' exact constrained accelerations and forces at a MuJoCo state (docs/MODEL.md §17.4).

MuJoCo's facet contact is a soft tendon equality: it asks ``J q̈ = a_ref`` (``a_ref = −b J q̇ − k r``, solref
``(τ, ζ)``) and leaves out the velocity-product term ``J̇q̇`` of the gap's true acceleration ``J q̈ + J̇q̇``. The
spring–damper absorbs the missing term: the trajectory follows the rigid contact to ``O(τ²)``. Its force at a sampled
state does not: with ``τ = 2·dt`` (the impact run's) Runge–Kutta's stages leave the constraint's violation off its
quasi-steady value by a fixed fraction of ``J̇q̇``, so MuJoCo's own ``efc_force`` and ``qacc`` at a step's end miss the
rigid contact's by ≈ 0.3 % of ``m J̇q̇``, at every time step (the fraction goes as ``(dt/τ)⁴``; docs/MODEL.md §17.4).

:func:`exact_facet_accelerations` solves instead the rigid constraint at the state: the accelerations and the
multipliers of

    M q̈ = f + Jᵀ λ,    J q̈ = −J̇q̇

with ``f = qfrc_smooth`` plus the forces of every other constraint row as MuJoCo has them, ``J`` the facet equalities'
rows (``mjEQ_TENDON`` of one tendon: its tendon's Jacobian) and ``J̇q̇`` each tendon's by a central difference of its
rate along ``q̇`` (:func:`tendon_jdots`). :func:`exact_outputs` puts them into the data (``qacc``, ``efc_force`` of
those rows, ``qfrc_constraint``) for the outputs computed inside it and gives MuJoCo's back after.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import mujoco
import numpy as np

__all__ = ["JDOT_STEP", "ExactFacets", "exact_facet_accelerations", "exact_outputs", "facet_jacobian", "facet_rows",
           "tendon_jdots"]

#: The step [s] of the central difference along q̇ (the positions move by q̇ · JDOT_STEP).
JDOT_STEP = 1e-6


def tendon_jdots(model: mujoco.MjModel, data: mujoco.MjData, tendons, scratch: mujoco.MjData | None = None
                 ) -> np.ndarray:
    """``J̇q̇`` of each of ``tendons`` [m/s² for a spatial tendon] at the state of ``data``: the derivative of the
    tendon's rate ``J(q) q̇`` along ``q̇`` at fixed ``q̇``, by a central difference of :data:`JDOT_STEP` (``data`` is
    not changed; ``scratch`` a spare :class:`mujoco.MjData` of ``model``)."""
    work = scratch if scratch is not None else mujoco.MjData(model)
    index = np.asarray(tendons, dtype=int)
    rates = []
    for sign in (1.0, -1.0):
        mujoco.mj_copyData(work, model, data)
        mujoco.mj_integratePos(model, work.qpos, data.qvel, sign * JDOT_STEP)
        mujoco.mj_fwdPosition(model, work)
        mujoco.mj_fwdVelocity(model, work)  # the tendons' rates J(q ± ε q̇) q̇
        rates.append(work.ten_velocity[index].copy())
    return (rates[0] - rates[1]) / (2.0 * JDOT_STEP)


def facet_rows(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """The active constraint rows of ``data`` that are a tendon equality of one tendon (the facets' bilateral
    contact, :mod:`mjjoint.scene.facets`)."""
    n = data.nefc
    rows = np.flatnonzero(data.efc_type[:n] == mujoco.mjtConstraint.mjCNSTR_EQUALITY)
    eq = data.efc_id[rows]
    keep = (model.eq_type[eq] == mujoco.mjtEq.mjEQ_TENDON) & (model.eq_obj2id[eq] < 0)
    return rows[keep]


@dataclass(frozen=True)
class ExactFacets:
    """The rigid facets' solution at one state: ``qacc`` (nv,), the facet rows of ``efc_force`` (``rows``) and their
    multipliers ``force`` (MuJoCo's sign: ``qfrc_constraint = Jᵀ efc_force``), ``jdot`` each row's ``J̇q̇``,
    ``qfrc_constraint`` (nv,) with them, and what the solve was made of: the rows' Jacobian ``J`` (rows, nv) and
    ``minv_jt`` (rows, nv), each row of ``J`` times ``M⁻¹`` (:class:`mjjoint.impact.step_bound.DampingRate` takes
    them at the same state)."""

    qacc: np.ndarray
    rows: np.ndarray
    force: np.ndarray
    jdot: np.ndarray
    qfrc_constraint: np.ndarray
    J: np.ndarray
    minv_jt: np.ndarray


def facet_jacobian(model: mujoco.MjModel, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The facet rows of the forwarded ``data`` (:func:`facet_rows`), their Jacobian ``J`` (rows, nv) and ``M⁻¹Jᵀ``
    as rows (rows, nv; each row of ``J`` times ``M⁻¹``)."""
    rows = facet_rows(model, data)
    J = data.efc_J.reshape(data.nefc, model.nv)[rows]  # dense: Scene sets mjJAC_DENSE
    minv_jt = np.empty((rows.size, model.nv))
    if rows.size:
        mujoco.mj_solveM(model, data, minv_jt, np.ascontiguousarray(J))
    return rows, J, minv_jt


def exact_facet_accelerations(model: mujoco.MjModel, data: mujoco.MjData, scratch: mujoco.MjData | None = None
                              ) -> ExactFacets:
    """The accelerations and facet forces of the rigid facets at the forwarded state of ``data`` (module
    docstring); ``data`` is not changed."""
    rows, J, minv_jt = facet_jacobian(model, data)
    other = data.qfrc_constraint - J.T @ data.efc_force[rows]  # every other row as MuJoCo has it
    f = data.qfrc_smooth + other
    minv_f = np.empty((1, model.nv))
    mujoco.mj_solveM(model, data, minv_f, f[None, :])
    if rows.size == 0:  # every facet open (contact mode)
        return ExactFacets(minv_f[0], rows, np.zeros(0), np.zeros(0), other, J, minv_jt)
    jdot = tendon_jdots(model, data, model.eq_obj1id[data.efc_id[rows]], scratch)
    force = np.linalg.solve(J @ minv_jt.T, -jdot - J @ minv_f[0])
    return ExactFacets(minv_f[0] + force @ minv_jt, rows, force, jdot, other + J.T @ force, J, minv_jt)


@contextmanager
def exact_outputs(model: mujoco.MjModel, data: mujoco.MjData, scratch: mujoco.MjData | None = None
                  ) -> Iterator[ExactFacets]:
    """Inside: ``data``'s ``qacc``, the facet rows' ``efc_force`` and ``qfrc_constraint`` are the rigid facets'
    (:func:`exact_facet_accelerations` at its forwarded state), so that what is computed from them (``mj_rnePost
    Constraint``'s body accelerations, the levels' F8) is; after, MuJoCo's own again."""
    exact = exact_facet_accelerations(model, data, scratch)
    saved = data.qacc.copy(), data.efc_force[exact.rows].copy(), data.qfrc_constraint.copy()
    data.qacc[:] = exact.qacc
    data.efc_force[exact.rows] = exact.force
    data.qfrc_constraint[:] = exact.qfrc_constraint
    try:
        yield exact
    finally:
        data.qacc[:], data.efc_force[exact.rows], data.qfrc_constraint[:] = saved
