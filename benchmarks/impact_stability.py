"""RK4's stability bound along the NBDL impact: the whole linearised motion against the damping's bound.

Along a run of the shipped head–neck scene (``assets/head_neck.xml``) at the default step under the shipped NBDL 15 g
pulse (1.0 and 1.2 times it), every :data:`PROFILE_EVERY` output rows: the eigenvalues of the linearised,
constrained motion ``[[0, I], [−M⁻¹K, −M⁻¹D]]`` on the null space of the facets' constraint rows (``K`` and ``D``
the derivatives of the tissue's and the drives' generalized forces ``qfrc_passive + qfrc_actuator`` by central
differences along each dof's position and velocity), the largest step ``dt_max`` with ``|R(λ dt)| ≤ 1`` for all of
them (RK4's amplification ``R(z) = 1 + z + z²/2 + z³/6 + z⁴/24``; bisection) and its dominant eigenvalue, beside the
bound a bounded run uses, ``REAL_AXIS / r`` with ``r`` the damping's largest rate from
:class:`mjjoint.impact.step_bound.DampingRate` (the power iteration, warm started row to row). Last line
``bound_vs_linearised_min: R``, the smallest ratio of the damping's bound to ``dt_max`` over the probes (≤ 1: the
damping's bound is no larger than the whole motion's). Run: ``python benchmarks/impact_stability.py``.
"""

from __future__ import annotations

import warnings

import mujoco
import numpy as np

from mjjoint.engine.exact_facets import facet_rows
from mjjoint.engine.scene import Scene
from mjjoint.impact.pulse import Pulse, read_pulse
from mjjoint.impact.report import NBDL_PULSE
from mjjoint.impact.run import ImpactCase, RangeWarning
from mjjoint.impact.step_bound import REAL_AXIS, DampingRate
from mjjoint.resources import data_path, scene_path

STEP = 1.4e-5
"""The probed run's fixed RK4 step [s] (below the bound everywhere on these pulses)."""
PROFILE_EVERY = 20
"""Output rows between two probes."""
DIFF = 1e-7
"""Step of the finite differences [m, rad; m/s, rad/s]."""


def amplification(z: np.ndarray) -> np.ndarray:
    return np.abs(1 + z + z * z / 2 + z ** 3 / 6 + z ** 4 / 24)


def stable_step(eigenvalues: np.ndarray) -> float:
    """The largest ``dt`` with ``|R(λ dt)| ≤ max(1, |exp(λ dt)|)`` for every eigenvalue (bisection): a mode that
    grows in the motion itself (a static instability of the folded neck, Re λ > 0) may grow as much in the step."""
    lo, hi = 0.0, 1e-2
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        z = eigenvalues * mid
        ok = np.all(amplification(z) <= np.maximum(1.0, np.exp(z.real)) * (1 + 1e-12))
        lo, hi = (mid, hi) if ok else (lo, mid)
    return lo


def linearised(m: mujoco.MjModel, d: mujoco.MjData, work: mujoco.MjData) -> np.ndarray:
    """The eigenvalues of the constrained linearised motion at the forwarded state of ``d`` (module docstring)."""
    n = m.nv
    K, D = np.zeros((n, n)), np.zeros((n, n))
    for j in range(n):
        for matrix, along in ((K, "qpos"), (D, "qvel")):
            pair = []
            for sign in (1.0, -1.0):
                mujoco.mj_copyData(work, m, d)
                if along == "qpos":
                    e = np.zeros(n)
                    e[j] = 1.0
                    mujoco.mj_integratePos(m, work.qpos, e, sign * DIFF)
                else:
                    work.qvel[j] += sign * DIFF
                mujoco.mj_forward(m, work)
                pair.append((work.qfrc_passive + work.qfrc_actuator).copy())
            matrix[:, j] = -(pair[0] - pair[1]) / (2 * DIFF)
    M = np.zeros((n, n))
    mujoco.mj_fullM(m, d, M)
    J = d.efc_J.reshape(d.nefc, n)[facet_rows(m, d)]
    N = np.linalg.svd(J)[2][J.shape[0]:].T if J.size else np.eye(n)
    Mr, Kr, Dr = N.T @ M @ N, N.T @ K @ N, N.T @ D @ N
    r = len(Mr)
    A = np.block([[np.zeros((r, r)), np.eye(r)], [-np.linalg.solve(Mr, Kr), -np.linalg.solve(Mr, Dr)]])
    return np.linalg.eigvals(A)


def profile(scene_file: str, pulse: Pulse) -> list[float]:
    """Print the stability bound every :data:`PROFILE_EVERY` rows of a run at :data:`STEP`; the ratios of the
    damping's bound to the whole motion's."""
    case = ImpactCase(Scene(scene_file), pulse, timestep=STEP)
    ratios = []
    m, d = case.scene.model, case.scene.data
    work, rate = mujoco.MjData(m), DampingRate(m)
    case.arm()
    for k in range(1, len(case.rows)):
        n, m.opt.timestep = case.steps_to(k)
        mujoco.mj_step(m, d, n)
        mujoco.mj_forward(m, d)
        r = rate(d)
        if k % PROFILE_EVERY == 0:
            lam = linearised(m, d, work)
            top, dt_max = lam[np.argmax(np.abs(lam))], stable_step(lam)
            ratios.append(REAL_AXIS / r / dt_max)
            print(f"  {case.rows[k] * 1e3:6.1f} ms  dt_max {dt_max:.3g} s  dominant {top.real:.4g}"
                  f"{top.imag:+.3g}j 1/s  damping's rate {r:.4g} 1/s (bound {REAL_AXIS / max(r, 1e-30):.3g} s)",
                  flush=True)
    case.arm(False)
    case.restore()
    return ratios


def main() -> None:
    pulse = read_pulse(data_path(NBDL_PULSE))
    ratios = []
    for a in (1.0, 1.2):
        print(f"RK4 stability bound along the run, {a:g} x the pulse (RK4 {STEP:g} s):")
        ratios += profile(str(scene_path("head_neck.xml")), Pulse(pulse.t, pulse.ax * a, pulse.az * a, pulse.theta * a))
    print(f"bound_vs_linearised_min: {min(ratios):.3f}")


if __name__ == "__main__":
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RangeWarning)
        main()
