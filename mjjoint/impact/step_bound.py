"""RK4's stability bound at an impact's state: the time step that follows the neck's fastest mode.

RK4 multiplies a mode of eigenvalue ``λ`` by ``R(z) = 1 + z + z²/2 + z³/6 + z⁴/24`` per step, ``z = λ dt``; the
step is stable while ``|R(z)| ≤ 1`` for every mode. In the head–neck scenes the fastest mode is a decaying one: a
real ``λ`` set by the tissue's damping on the bodies' inertia, with the facets' constraint rows held
(``benchmarks/impact_stability.py`` measures the whole linearised motion, stiffness and damping, against it). On the
negative real axis the bound is ``dt ≤`` :data:`REAL_AXIS` ``/ r``, ``r`` the largest rate of the constrained
generalized eigenproblem ``D v = r M v``, ``J v = 0`` (``D = −∂f/∂q̇`` of the tissue's and the drives' generalized
forces ``f = qfrc_passive + qfrc_actuator``, ``M`` the mass matrix, ``J`` the facets' rows).

:class:`DampingRate` estimates ``r`` at each output row by a power iteration on ``P M⁻¹ D`` (``P`` the M-orthogonal
projection onto the facets' null space), warm started from the row before: each iteration one directional central
difference of MuJoCo's velocity and actuation stages on a spare data, one solve with ``M``. A run whose setting has a
``safety`` (:class:`mjjoint.impact.run.Setting`) steps each output interval at ``min(timestep, safety · REAL_AXIS /
r)``: large steps where the neck is soft, short ones where a ligament's damping is stiff (docs/PERFORMANCE.md).
"""

from __future__ import annotations

import mujoco
import numpy as np

from mjjoint.engine.exact_facets import ExactFacets, facet_jacobian

__all__ = ["DIFFERENCE", "ITERATIONS", "REAL_AXIS", "DampingRate", "bounded_step"]

REAL_AXIS = 2.785293563405282
"""RK4's stability limit on the negative real axis: the root ``x`` of ``R(−x) = 1``."""
ITERATIONS = 3
"""Power iterations per output row (warm started from the row before)."""
DIFFERENCE = 1e-7
"""Step of the central difference along q̇ [m/s, rad/s per unit of the normalised direction]."""


def _forces(m: mujoco.MjModel, w: mujoco.MjData) -> np.ndarray:
    """The tissue's and the drives' generalized forces of ``w`` after its velocity and actuation stages."""
    mujoco.mj_fwdVelocity(m, w)
    mujoco.mj_fwdActuation(m, w)
    return w.qfrc_passive + w.qfrc_actuator


class DampingRate:
    """The largest rate ``r`` [1/s] of the constrained damping at a forwarded state (module docstring).

    Parameters
    ----------
    m : mujoco.MjModel
        The scene's model; the estimator keeps a spare data of it and the last iterate.
    """

    def __init__(self, m: mujoco.MjModel):
        self.m, self.work = m, mujoco.MjData(m)
        self.v = np.ones(m.nv)

    def __call__(self, d: mujoco.MjData, facets: ExactFacets | None = None) -> float:
        """``r`` at the state of ``d`` (forwarded: its mass matrix factor and constraint rows current); ``d`` is not
        changed. ``facets``: the rigid facets' solve at this same state (its rows' ``J`` and ``M⁻¹Jᵀ``, the same
        numbers as made here), or None to make them."""
        m, w = self.m, self.work
        _, J, minv_jt = facet_jacobian(m, d) if facets is None else (facets.rows, facets.J, facets.minv_jt)
        held_rows = J.shape[0] > 0
        if held_rows:
            schur = J @ minv_jt.T

        def held(x: np.ndarray) -> np.ndarray:  # P x: x less what moves the facets' rows
            return x - minv_jt.T @ np.linalg.solve(schur, J @ x) if held_rows else x

        mujoco.mj_copyData(w, m, d)
        v, rate = held(self.v), 0.0
        minv_dv, mv = np.empty((1, m.nv)), np.empty(m.nv)
        for _ in range(ITERATIONS):
            v = v / np.linalg.norm(v)
            w.qvel[:] = d.qvel + DIFFERENCE * v
            plus = _forces(m, w).copy()
            w.qvel[:] = d.qvel - DIFFERENCE * v
            dv = (_forces(m, w) - plus) / (2.0 * DIFFERENCE)  # D v
            mujoco.mj_mulM(m, d, mv, v)
            rate = float(v @ dv) / float(v @ mv)  # the Rayleigh quotient of (D, M) on the null space
            mujoco.mj_solveM(m, d, minv_dv, dv[None, :])
            v = held(minv_dv[0])
        self.v = v
        return max(rate, 0.0)


def bounded_step(rate: float, safety: float, largest: float) -> float:
    """The step [s] of an output interval: ``min(largest, safety · REAL_AXIS / rate)`` (``largest`` without damping)."""
    return min(largest, safety * REAL_AXIS / rate) if rate > 0.0 else largest
