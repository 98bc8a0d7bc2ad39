"""The velocity-product term J̇q̇ of a facet's gap tendon, which MuJoCo's constraints omit (issue 22, deliverable 4).

MuJoCo enforces a constraint row at the acceleration level as ``J q̈ = a_ref`` (softened), with
``a_ref = −b J q̇ − k r`` (``k = 1/(d_max τ ζ)²``, ``b = 2/(d_max τ)``, ``solref = (τ, ζ)``, ``d_max`` the
impedance's); the gap's true acceleration is ``J q̈ + J̇ q̇``. The missing ``J̇ q̇`` is absorbed by the constraint's
spring: in a steady state the constraint force is the right one (it supplies ``m_eff J̇q̇``) and the price is a gap of
``r_J = J̇q̇ (d_max τ ζ)²`` (docs/VALIDATION.md §7 measures it on the NBDL run against the soft constraint's whole gap).
"""

from __future__ import annotations

import mujoco
import numpy as np

__all__ = ["JDOT_STEP", "gap_error_of_jdot", "tendon_jdot"]

#: The step [s] of the central difference along q̇ (the positions move by q̇ · JDOT_STEP).
JDOT_STEP = 1e-6


def tendon_jdot(model: mujoco.MjModel, data: mujoco.MjData, tendon: int, scratch: mujoco.MjData | None = None
                ) -> float:
    """``J̇q̇`` of ``tendon`` [m/s² for a spatial tendon] at the state of ``data``: the derivative of the tendon's rate
    ``J(q) q̇`` along ``q̇`` at fixed ``q̇``, by a central difference of :data:`JDOT_STEP` (``data`` is not changed;
    ``scratch`` a spare :class:`mujoco.MjData` of ``model``)."""
    work = scratch if scratch is not None else mujoco.MjData(model)
    rates = []
    for sign in (1.0, -1.0):
        mujoco.mj_copyData(work, model, data)
        mujoco.mj_integratePos(model, work.qpos, data.qvel, sign * JDOT_STEP)
        mujoco.mj_fwdPosition(model, work)
        mujoco.mj_fwdVelocity(model, work)  # the tendon's rate J(q ± ε q̇) q̇
        rates.append(float(work.ten_velocity[tendon]))
    return (rates[0] - rates[1]) / (2.0 * JDOT_STEP)


def gap_error_of_jdot(jdot: float, solref: np.ndarray, solimp: np.ndarray) -> float:
    """The steady gap ``r_J = J̇q̇ (d_max τ ζ)²`` [m] that the missing term leaves (module docstring); ``solref``
    ``(τ, ζ)`` with τ > 0, ``solimp`` MuJoCo's five impedance numbers (``d_max`` the second)."""
    tau, zeta = float(solref[0]), float(solref[1])
    return jdot * (float(solimp[1]) * tau * zeta) ** 2
