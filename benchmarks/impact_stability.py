"""RK4's stability bound along the NBDL impact, and a time step that follows it, measured against the fixed default.

Along a run of the shipped head–neck scene (``assets/head_neck.xml``) under the shipped NBDL 15 g pulse, the
fastest decaying mode of the neck sets RK4's largest stable step: the step's amplification ``R(z) = 1 + z + z²/2 +
z³/6 + z⁴/24`` must stay within the unit circle for every eigenvalue ``λ`` of the linearised motion, ``z = λ dt``
(on the negative real axis ``|z| ≤ 2.785``).

* ``--profile`` (every :data:`PROFILE_EVERY` rows, at 1.0 and 1.2 times the pulse): the eigenvalues of the
  linearised, constrained motion at the row's state, ``[[0, I], [−M⁻¹K, −M⁻¹D]]`` on the null space of the facets'
  constraint rows, ``K`` and ``D`` the derivatives of the tissue's and the drives' generalized forces
  (``qfrc_passive + qfrc_actuator``) by central differences along each dof's position and velocity; the bound
  ``dt_max`` is the largest step with ``|R(λ dt)| ≤ 1`` for all of them (bisection), printed with the dominant
  eigenvalue and, beside it, the largest rate of the damping alone (:func:`damping_rate`).
* the schedule (always): at each output row the step is ``min(CAP, SAFETY · 2.785 / r)``, ``r`` the damping's
  largest rate at the row's state (:func:`damping_rate`: a power iteration on the constrained ``M⁻¹D``, warm started
  from the row before, whose each iteration is one directional difference of MuJoCo's velocity stage), against the
  default fixed step (:data:`mjjoint.impact.run.DEFAULT_SETTING`) in the same process: steps, CPU time, and the
  benchmark's rule (``benchmarks/impact_precision.py``): the largest deviation from the cached reference over every
  column as a fraction of its range over the whole 299 ms and 0–80 ms, and at 0.8 and 1.2 times the pulse from RK4
  at 5e-6 s.

The schedule is measured here, not offered by ``mjjoint impact``. Last line ``schedule_vs_default_cpu: R`` (the
schedule's CPU time over the default's, the mean pulse). Run: ``python benchmarks/impact_stability.py [--profile]``.
"""

from __future__ import annotations

import sys
import time
import warnings

import mujoco
import numpy as np
from impact_precision import AMPLITUDES, FINEST, read_reference, worst

from mjjoint.check.impact import column_floors, head_neck_description
from mjjoint.engine.exact_facets import facet_rows
from mjjoint.engine.scene import Scene
from mjjoint.impact.pulse import Pulse, read_pulse
from mjjoint.impact.report import NBDL_PULSE
from mjjoint.impact.run import DEFAULT_SETTING, ImpactCase, RangeWarning, run_impact, step_case
from mjjoint.resources import data_path, scene_path

REAL_AXIS = 2.785293563405282
"""RK4's stability limit on the negative real axis: the root of ``R(-x) = 1``, ``x > 0``."""
CAP = 2.5e-5
"""The schedule's largest step [s] (RK4's truncation error: 0–80 ms at 2.5e-5 s measures 6.7e-6 of range)."""
SAFETY = 0.8
"""The schedule's step as a fraction of the damping's real-axis bound."""
ITERATIONS = 3
"""Power iterations per output row (warm started)."""
PROFILE_EVERY = 20
"""Output rows between two eigenvalue probes of ``--profile``."""
DIFF = 1e-7
"""Step of the finite differences [m, rad; m/s, rad/s]."""


def forces(m: mujoco.MjModel, w: mujoco.MjData) -> np.ndarray:
    """The tissue's and the drives' generalized forces of ``w`` after its velocity and actuation stages."""
    mujoco.mj_fwdVelocity(m, w)
    mujoco.mj_fwdActuation(m, w)
    return w.qfrc_passive + w.qfrc_actuator


class DampingRate:
    """The largest rate of the constrained damping ``M⁻¹D`` (``D = −∂f/∂q̇``) at a forwarded state: a power iteration
    on the facets' null space (M-orthogonal projection), warm started from the vector of the call before."""

    def __init__(self, m: mujoco.MjModel):
        self.m, self.work = m, mujoco.MjData(m)
        self.v = np.ones(m.nv)

    def _project(self, d: mujoco.MjData, J: np.ndarray, minv_jt: np.ndarray, x: np.ndarray) -> np.ndarray:
        """``x`` less its part that moves the facets' rows (``P = I − M⁻¹Jᵀ (J M⁻¹ Jᵀ)⁻¹ J``)."""
        if J.size == 0:
            return x
        return x - minv_jt.T @ np.linalg.solve(J @ minv_jt.T, J @ x)

    def __call__(self, d: mujoco.MjData) -> float:
        m, w = self.m, self.work
        rows = facet_rows(m, d)
        J = d.efc_J.reshape(d.nefc, m.nv)[rows]
        minv_jt = np.empty((rows.size, m.nv))
        if rows.size:
            mujoco.mj_solveM(m, d, minv_jt, np.ascontiguousarray(J))
        mujoco.mj_copyData(w, m, d)
        v = self._project(d, J, minv_jt, self.v)
        rate = 0.0
        out = np.empty((1, m.nv))
        for _ in range(ITERATIONS):
            v = v / np.linalg.norm(v)
            w.qvel[:] = d.qvel + DIFF * v
            plus = forces(m, w).copy()
            w.qvel[:] = d.qvel - DIFF * v
            dv = -(plus - forces(m, w)) / (2 * DIFF)  # D v
            mujoco.mj_solveM(m, d, out, dv[None, :])
            mv = np.empty((1, m.nv))
            mujoco.mj_mulM(m, d, mv[0], v)
            rate = float(v @ dv) / float(v @ mv[0])  # Rayleigh quotient of (D, M) on the null space
            v = self._project(d, J, minv_jt, out[0])
        self.v = v
        return max(rate, 0.0)


def amplification(z: np.ndarray) -> np.ndarray:
    return np.abs(1 + z + z * z / 2 + z ** 3 / 6 + z ** 4 / 24)


def stable_step(eigenvalues: np.ndarray) -> float:
    """The largest ``dt`` with ``|R(λ dt)| ≤ 1`` for every eigenvalue (bisection)."""
    lo, hi = 0.0, 1e-2
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if np.all(amplification(eigenvalues * mid) <= 1 + 1e-12) else (lo, mid)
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


def profile(scene_file: str, pulse: Pulse) -> None:
    """Print the stability bound every :data:`PROFILE_EVERY` rows of a run at the default step."""
    case = ImpactCase(Scene(scene_file), pulse, timestep=DEFAULT_SETTING.timestep)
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
            top = lam[np.argmax(np.abs(lam))]
            print(f"  {case.rows[k] * 1e3:6.1f} ms  dt_max {stable_step(lam):.3g} s  dominant {top.real:.4g}"
                  f"{top.imag:+.3g}j 1/s  damping's rate {r:.4g} 1/s (bound {REAL_AXIS / max(r, 1e-30):.3g} s)",
                  flush=True)
    case.arm(False)
    case.restore()


def scheduled(scene_file: str, pulse: Pulse, cap: float = CAP, safety: float = SAFETY):
    """A run whose step follows the damping's bound, row by row (module docstring); (result, CPU time)."""
    cpu = time.process_time()
    case = ImpactCase(Scene(scene_file), pulse, timestep=DEFAULT_SETTING.timestep)
    rate = DampingRate(case.scene.model)
    d = case.scene.data
    fixed = case.steps_to

    def steps_to(k: int) -> tuple[int, float]:
        r = rate(d)  # d is forwarded: the row before was just recorded
        case.timestep = min(cap, safety * REAL_AXIS / r) if r > 0 else cap
        return fixed(k)

    case.steps_to = steps_to
    result = step_case(case)
    return result, time.process_time() - cpu


def fixed_run(scene_file: str, pulse: Pulse, timestep: float):
    cpu = time.process_time()
    result = run_impact(Scene(scene_file), pulse, timestep=timestep)
    return result, time.process_time() - cpu


def main() -> None:
    scene_file, pulse_path = str(scene_path("head_neck.xml")), data_path(NBDL_PULSE)
    scene = Scene(scene_file)
    pulse = read_pulse(pulse_path)
    if "--profile" in sys.argv:
        for a in (1.0, 1.2):
            print(f"RK4 stability bound along the run, {a:g} x the pulse (default step {DEFAULT_SETTING.name}):")
            profile(scene_file, Pulse(pulse.t, pulse.ax * a, pulse.az * a, pulse.theta * a))
    reference = read_reference(scene, pulse_path)
    floors = column_floors(head_neck_description(scene.model)["head"])
    base, base_cpu = fixed_run(scene_file, pulse, DEFAULT_SETTING.timestep)
    mine, cpu = scheduled(scene_file, pulse)
    for name, r, c in ((f"default {DEFAULT_SETTING.name}", base, base_cpu),
                       (f"schedule cap {CAP:g} s, safety {SAFETY:g}", mine, cpu)):
        whole = worst(r.columns, reference, floors) if not r.diverged else (float("inf"), "diverged")
        valid = worst(r.columns, reference, floors, 0.080)
        print(f"{name:34s} steps {r.steps:6d} CPU {c:5.2f} s ({c / r.steps * 1e6:5.1f} us/step with the rows)  "
              f"0-299 ms {whole[0]:.3g} ({whole[1]})  0-80 ms {valid[0]:.3g} ({valid[1]})", flush=True)
    for a in AMPLITUDES:
        scaled = Pulse(pulse.t, pulse.ax * a, pulse.az * a, pulse.theta * a)
        fine, _ = fixed_run(scene_file, scaled, FINEST)
        r, c = scheduled(scene_file, scaled)
        dev = worst(r.columns, fine.columns, floors) if not r.diverged else (float("inf"), "diverged")
        print(f"schedule at {a:g} x the pulse against RK4 {FINEST:g} s: {dev[0]:.3g} ({dev[1]}), steps {r.steps}",
              flush=True)
    print(f"schedule_vs_default_cpu: {cpu / base_cpu:.2f}")


if __name__ == "__main__":
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RangeWarning)
        main()
