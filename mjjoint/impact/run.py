"""An impact run: the head–neck scene (:mod:`mjjoint.scene.head_neck`) with T1 driven by a pulse.

MuJoCo integrates the whole scene (RK4 by default) with gravity on. MuJoCo's control callback, at every
Runge–Kutta stage, sets the generalized forces of

* T1's three driven joints: armature × the pulse's acceleration (:class:`mjjoint.impact.pulse.BaseMotion`), so
  T1 follows the pulse (the joints' armature, :data:`mjjoint.scene.head_neck.BASE_ARMATURE`, makes the neck's
  reaction negligible; the tracking error is part of the result, ``base_tracking``, None with a held T1);
* the C0–C2 hinge: its bilinear moment (:class:`mjjoint.scene.head_neck.UpperNeck`), its damping and the preload
  that holds the head upright at rest.

The run starts at rest in the engine's own static equilibrium under gravity with T1 held (Newton's method on the
neck's and the head's degrees of freedom, the same at every time step: :mod:`mjjoint.impact.start`), then samples the
state at the pulse's times, judging every sample against the model's range (:mod:`mjjoint.impact.validity`).

A run that leaves physics is stopped as **diverged** (:func:`divergence`: a non-finite value, MuJoCo's accelerations
reset, a level beyond :data:`DIVERGED_ROTATION_DEG` or the head or C0–C2 beyond :data:`DIVERGED_HEAD_ROTATION_DEG`,
the head's acceleration beyond :data:`DIVERGED_ACCELERATION_G`): the row that shows it is dropped, the rows before are
kept, and the result says when (``stopped_at``) and why (``stop_reason``). Angles are continuous (the head's is
unwrapped row to row).
Upper-neck loads are the head's Newton–Euler balance: the force of the neck on the head F = m (a_G − g) and its
moment about the hinge M = I α + r_G × F, expressed in the head's axes (x anterior, z superior); reported as SAE
J211 upper-neck loads: Fx = the force along the head's x, Fz = −(the force along the head's z) (tension positive),
My = −M (the neck's internal moment, flexion positive).
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, field

import mujoco
import numpy as np

from mjjoint.engine.dynamic import INTEGRATORS, _control_callback
from mjjoint.engine.scene import Scene
from mjjoint.errors import InputError, MjjointError, MjjointWarning
from mjjoint.impact.pulse import BaseMotion, Pulse, output_rows
from mjjoint.impact.start import solve_static_start
from mjjoint.impact.validity import Validity, ValidityTracker
from mjjoint.scene.head_neck import (
    BASE_JOINTS,
    HEAD_BODY,
    HEAD_JOINT,
    OC_SITE,
    PULSE_TABLE,
    PULSE_TABLE_HEADER,
    Head,
    read_head,
)
from mjjoint.units import STANDARD_GRAVITY
from mjjoint_reference.history import RangeNote

__all__ = ["DEFAULT_TIMESTEP", "DIVERGED_ACCELERATION_G", "DIVERGED_HEAD_ROTATION_DEG", "DIVERGED_ROTATION_DEG",
           "DRIVES", "SOLVER_TOLERANCE", "ImpactCase", "ImpactResult", "RangeWarning", "divergence",
           "fill_pulse_table", "pulse_table_capacity", "run_impact"]

DEFAULT_TIMESTEP = 1e-5
"""MuJoCo time step of impact runs [s] (its convergence: docs/VALIDATION.md, the NBDL section)."""


SOLVER_TOLERANCE = 1e-12
"""MuJoCo's constraint-solver tolerance in impact runs. At MuJoCo's default 1e-8 the solver stops early here: the
driven joints' generalized forces (armature × acceleration, ≈ 1e10 N) set its scale, and the facet forces come out
≈ 0.5 % off (L1.F8 409.4 instead of 407.6 N after a 30 ms, 10 g ramp; head rotation 0.02 % off), found by the
cross-check of the driven base against d'Alembert forces on a held T1 (``drive="inertial"``,
``tests/impact/test_head_neck.py``), which agree to 1e-8 at 1e-12."""


DIVERGED_ROTATION_DEG = 90.0
"""A level's rotation from home [deg] beyond which an impact run is stopped as diverged: this project's choice,
stated. Three times the validity horizon's level limit (:data:`mjjoint.impact.validity.LEVEL_ROTATION_LIMIT_DEG`,
30°) and as much as the whole head's flexion in the NBDL 15 g volunteers (78–94°), which all the levels and C0–C2
share: one joint there has folded, and nothing the chain computes is a neck."""

DIVERGED_HEAD_ROTATION_DEG = 180.0
"""The head's angle change and the C0–C2 hinge's angle [deg] beyond which an impact run is stopped as diverged: this
project's choice, stated. A half turn: a head past it has gone through its own chest. Chosen so that only the
impossible crosses it: the paper's chain folds at the extrapolated C0–C2 hinge (136° head rotation under the mean
NBDL pulse, 152° under volunteer 1637's, docs/VALIDATION.md §7) but stays numerically sound, and those whole-run
figures stay as diagnostics (flagged not results: they are past the validity horizon anyway)."""

DIVERGED_ACCELERATION_G = 1000.0
"""The head mass centre's acceleration [g] beyond which an impact run is stopped as diverged: this project's choice,
stated. The NBDL 15 g volunteers' head peaks near 20 g and automotive head injury criteria sit below 100–150 g;
1000 g is reached only by a numerical blow-up (the shipped physiological neck's run, once folded, reached 40,000 g)."""

DRIVES = ("base", "callback", "inertial")
"""How T1's motion is imposed (:func:`run_impact`)."""


class RangeWarning(MjjointWarning):
    """An impact run left the range its constants were measured on."""


@dataclass
class ImpactResult:
    """Columns at the pulse's times (SI, angles in rad unless named ``_deg``) and the run's settings."""

    columns: dict[str, np.ndarray]
    timestep: float
    integrator: str
    steps: int
    wall_s: float
    diverged: bool = False
    """Whether the run left physics and was stopped (:func:`divergence`); not the static start's stability
    (``start_omega2``)."""
    stopped_at: float | None = None
    """The time of the first row that showed the divergence [s] (dropped; the rows before are kept)."""
    stop_reason: str | None = None
    start_residual: float = 0.0
    base_tracking: float | None = 0.0
    """Largest |T1's acceleration − the pulse's| over the sampled times [m/s²]; None with ``drive="inertial"`` (T1
    is held there: it does not follow the pulse, and there is nothing to track)."""
    start_omega2: float = float("nan")
    """The static start's slowest mode, ω² [1/s²] (negative: an unstable equilibrium; :mod:`mjjoint.impact.start`)."""
    warnings: list[RangeNote] = field(default_factory=list)
    """Every warning of the run, each with its kind, subject, first time, value, limit and unit (the static start's
    stability, then the validity notes in time order, the C0–C2 hinge's extrapolation among them)."""
    level_names: tuple[str, ...] = ()
    validity: Validity | None = None
    """The range warnings per element and level and the validity horizon (:mod:`mjjoint.impact.validity`)."""


def _dofs(m: mujoco.MjModel, names) -> np.ndarray:
    return np.array([m.jnt_dofadr[m.joint(n).id] for n in names])


def _subtree(m: mujoco.MjModel, root: int) -> np.ndarray:
    """Whether each body lies in the subtree below body ``root`` (its descendants, ``root`` excluded), by the
    bodies' parents (``body_parentid``: a parent's id is below its child's)."""
    inside = np.zeros(m.nbody, dtype=bool)
    for b in range(root + 1, m.nbody):
        parent = int(m.body_parentid[b])
        inside[b] = parent == root or inside[parent]
    return inside


def _angle_y(mat: np.ndarray) -> float:
    return math.atan2(mat[0, 2], mat[0, 0])


def _unwrap(angle: float, previous: float) -> float:
    """``angle`` [rad] moved by whole turns to lie within half a turn of ``previous`` (a continuous history)."""
    return angle - 2.0 * math.pi * round((angle - previous) / (2.0 * math.pi))


def divergence(values: dict[str, float]) -> str | None:
    """Why the output row ``values`` (:meth:`ImpactCase.record`'s columns) is not physics, or None if it is.

    Non-finite values; a level's rotation from home (``L<k>.rot_deg``) beyond :data:`DIVERGED_ROTATION_DEG`, the
    head's angle change or the C0–C2 hinge's angle beyond :data:`DIVERGED_HEAD_ROTATION_DEG`; the head mass centre's
    acceleration beyond :data:`DIVERGED_ACCELERATION_G`.
    """
    bad = [k for k, v in values.items() if not math.isfinite(v)]
    if bad:
        return f"non-finite {bad[0]}"
    limits = {k: DIVERGED_ROTATION_DEG for k in values if k.endswith(".rot_deg") and k.startswith("L")}
    limits.update(c0c2_rot_deg=DIVERGED_HEAD_ROTATION_DEG, head_rot_deg=DIVERGED_HEAD_ROTATION_DEG)
    for k, limit in limits.items():
        if abs(values[k]) > limit:
            return f"{k} {values[k]:.4g} deg beyond +-{limit:g} deg: the chain has folded"
    a_g = math.hypot(values["head_ax"], values["head_az"]) / STANDARD_GRAVITY
    if a_g > DIVERGED_ACCELERATION_G:
        return (f"head acceleration {a_g:.4g} g beyond the {DIVERGED_ACCELERATION_G:g} g of any crash response "
                f"(DIVERGED_ACCELERATION_G)")
    return None


def _validate(scene: Scene, pulse: Pulse, timestep: float, integrator: str, drive: str,
              duration: float | None) -> Head:
    head: Head | None = read_head(scene.model)
    if head is None:
        raise InputError("scene", "a head-neck scene (mjjoint chain of a description with a 'head', docs/CHAIN.md §8)",
                         "a scene without a head")
    if integrator not in INTEGRATORS:
        raise InputError("integrator", f"one of {tuple(INTEGRATORS)}", integrator)
    if not timestep > 0:
        raise InputError("timestep", "a positive time step [s]", timestep)
    if duration is not None and not (math.isfinite(duration) and duration >= 0.0):
        raise InputError("duration", f"a time >= 0 [s] (0: the static start only; the pulse ends at "
                         f"{pulse.t[-1]:g} s)", duration)
    if drive not in DRIVES:
        raise InputError("drive", f"one of {DRIVES}", drive)
    if drive == "inertial" and np.any(pulse.theta != 0.0):
        raise InputError("drive", "a pulse without rotation for drive='inertial'", "theta != 0")
    return head


def pulse_table_capacity(model: mujoco.MjModel) -> int:
    """How many pulse rows the model's pulse table (:data:`mjjoint.scene.head_neck.PULSE_TABLE`) holds; 0 without
    one."""
    if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, PULSE_TABLE) < 0:
        return 0
    return max(0, (model.numeric(PULSE_TABLE).data.size - PULSE_TABLE_HEADER) // 5)


def fill_pulse_table(model: mujoco.MjModel, motion: BaseMotion, base: np.ndarray, head_dof: int, head_qpos: int,
                     preload: float) -> np.ndarray | None:
    """The model's pulse table (:data:`mjjoint.scene.head_neck.PULSE_TABLE`, a writable view) filled for
    ``motion`` and unarmed; None if the model has none or the pulse has more rows than it holds.

    The rows are :meth:`BaseMotion.table`'s: the plugin evaluates from them what :meth:`BaseMotion.acceleration`
    gives, with the same arithmetic.
    """
    capacity = pulse_table_capacity(model)
    t, accel = motion.table()
    if capacity == 0 or len(t) > capacity:
        return None
    tab = model.numeric(PULSE_TABLE).data
    tab[:] = 0.0
    tab[1:PULSE_TABLE_HEADER] = [len(t), *base, head_dof, head_qpos, preload]
    tab[PULSE_TABLE_HEADER:PULSE_TABLE_HEADER + len(t)] = t
    body = PULSE_TABLE_HEADER + capacity
    tab[body:body + accel.size] = accel.ravel()
    return tab


def _saved_options(m: mujoco.MjModel) -> dict:
    """What an :class:`ImpactCase` changes in its scene's model, to give back (:meth:`ImpactCase.restore`)."""
    return {"timestep": m.opt.timestep, "integrator": m.opt.integrator, "tolerance": m.opt.tolerance,
            "eq_solref": m.eq_solref.copy(), "tendon_solref_lim": m.tendon_solref_lim.copy()}


class ImpactCase:
    """One impact run set up and at rest: stepped row by row (by :func:`run_impact`, or on native threads by
    :mod:`mjjoint.impact.sweep`), recorded at the pulse's rows, and turned into an :class:`ImpactResult`.

    The constructor does :func:`run_impact`'s set-up (its parameters): the model's options (given back by
    :meth:`result`, or at once where the set-up fails: the caller's model is left as it was), the static start with T1
    held, T1's initial velocity, row 0's record; then, with ``drive="base"``, it fills the scene's pulse table
    (:func:`fill_pulse_table`), which :meth:`arm` hands to the engine plugin (the step without Python);
    ``drive="callback"``, ``"inertial"`` (or a scene without room for the pulse) apply the drive and the C0–C2
    hinge from MuJoCo's control callback (:attr:`callback`).
    """

    def __init__(self, scene: Scene, pulse: Pulse, *, timestep: float = DEFAULT_TIMESTEP, integrator: str = "RK4",
                 duration: float | None = None, drive: str = "base"):
        head = _validate(scene, pulse, timestep, integrator, drive, duration)
        self.scene, self._saved = scene, _saved_options(scene.model)
        try:
            self._set_up(scene, pulse, head, timestep, integrator, duration, drive)
        except BaseException:
            self.restore()
            raise

    def _set_up(self, scene: Scene, pulse: Pulse, head: Head, timestep: float, integrator: str,
                duration: float | None, drive: str) -> None:
        self.head, self.timestep, self.integrator = head, timestep, integrator
        m, d = scene.model, scene.data
        m.opt.timestep = timestep
        m.opt.integrator = INTEGRATORS[integrator]
        m.opt.tolerance = SOLVER_TOLERANCE
        base = _dofs(m, BASE_JOINTS)
        head_dof = int(_dofs(m, [HEAD_JOINT])[0])
        head_qpos = int(m.jnt_qposadr[m.joint(HEAD_JOINT).id])
        free = np.setdiff1d(np.arange(m.nv), base)
        armature = m.dof_armature[base].copy()
        self.motion = motion = BaseMotion(pulse)
        neck = head.upper_neck
        preload = head.preload
        self.rows = output_rows(pulse.t, duration)
        moving = _subtree(m, m.body(scene.chain.vertebrae[0]).id)  # T1's subtree (T1 held: the bodies on it)
        masses = m.body_mass[moving]

        def apply(_m, data) -> None:
            """The control callback: T1's drive and the C0–C2 hinge's moment, at every stage."""
            accel = motion.acceleration(data.time)
            if drive == "inertial":
                data.xfrc_applied[moving, 0] = -masses * accel[0]
                data.xfrc_applied[moving, 2] = -masses * accel[1]
            else:
                data.qfrc_applied[base] = armature * accel
            angle, rate = data.qpos[head_qpos], data.qvel[head_dof]
            data.qfrc_applied[head_dof] = preload + float(neck.moment(angle)) - neck.damping * rate

        def at_rest(_m, data) -> None:
            apply(_m, data)
            data.qfrc_applied[base] = 0.0
            data.xfrc_applied[:] = 0.0

        scene.reset()
        d.time = 0.0
        start = solve_static_start(scene, free, at_rest, head.mass * float(np.linalg.norm(m.opt.gravity)),
                                   2 * timestep)  # the facet constraints' solref: 2 dt (the start's: START_TIMECONST)
        self.start_residual, self.start_omega2 = start.residual, start.omega2_min
        d.qvel[base] = motion.initial_velocity()
        self.table = fill_pulse_table(m, motion, base, head_dof, head_qpos, preload) if drive == "base" else None
        self.callback = None if self.table is not None else apply
        """MuJoCo's control callback the steps need (None: the plugin applies the drive from the armed table)."""
        self._bodies = {"head": m.body(HEAD_BODY).id, "T1": m.body(scene.chain.vertebrae[0]).id}
        self._oc = m.site(OC_SITE).id
        self._qpos = {k: int(m.jnt_qposadr[m.joint(k).id]) for k in BASE_JOINTS}
        self._head_qpos = head_qpos
        self._level_keys = [(f"L{k}.rot_deg", f"L{k}.F8", [f"L{k}.{e.name}" for e in level.joint.elements],
                             level.joint.gamma) for k, level in enumerate(scene.levels, start=1)]
        """Per level the output columns' names (``L<k>.rot_deg``, ``L<k>.F8``, ``L<k>.<element>``) and its home γ."""
        self._head_angle0: float | None = None
        self._keys: list[str] = []
        self._rows: list[list[float]] = []
        self.tracking: float | None = None if drive == "inertial" else 0.0
        self.steps = 0
        self.diverged, self.stopped_at, self.stop_reason = False, None, None
        self.validity = ValidityTracker(scene)
        reason = self.record(0.0)
        if reason is not None:
            raise MjjointError(f"impact run: the static start is not physics ({reason})")

    def restore(self) -> None:
        """Give the scene's model back the options the run set (time step, integrator, solver tolerance, the
        facet constraints' solref) as they were before the case (idempotent). The pulse table keeps the pulse,
        disarmed (:meth:`arm`)."""
        m, saved = self.scene.model, self._saved
        m.opt.timestep, m.opt.integrator, m.opt.tolerance = saved["timestep"], saved["integrator"], saved["tolerance"]
        m.eq_solref[:] = saved["eq_solref"]
        m.tendon_solref_lim[:] = saved["tendon_solref_lim"]

    def arm(self, on: bool = True) -> None:
        """Arm (or disarm) the scene's pulse table: while armed, every forward evaluation applies the drive."""
        if self.table is not None:
            self.table[0] = 1.0 if on else 0.0

    def steps_to(self, k: int) -> tuple[int, float]:
        """Steps and their length [s] from row ``k − 1`` to row ``k`` (a whole number of steps per interval)."""
        span = self.rows[k] - self.rows[k - 1]
        n = max(1, round(span / self.timestep))
        return n, span / n

    def record(self, t: float) -> str | None:
        """Add the output row of time ``t`` (the current state) to the columns, or, where it is not physics
        (:func:`divergence`), add nothing and say why."""
        m, d, head = self.scene.model, self.scene.data, self.head
        bodies, gvec = self._bodies, m.opt.gravity
        mujoco.mj_forward(m, d)
        mujoco.mj_rnePostConstraint(m, d)
        acc = np.zeros(6)
        mujoco.mj_objectAcceleration(m, d, mujoco.mjtObj.mjOBJ_BODY, bodies["head"], acc, 0)
        proper = acc[3:].copy()  # a_G − g (MuJoCo's cacc carries −g)
        a_g = proper + gvec
        alpha = float(acc[1])
        hmat = d.xmat[bodies["head"]].reshape(3, 3)  # the head's axes (its inertia is diagonal in them)
        force = head.mass * proper  # F = m (a_G − g), world
        r_head = m.body_ipos[bodies["head"]]
        arm = hmat @ np.array([r_head[0], 0.0, r_head[2]])
        moment = float(m.body_inertia[bodies["head"]][1]) * alpha + (arm[2] * force[0] - arm[0] * force[2])  # (r×F)_Y
        fx = float(hmat[:, 0] @ force)
        fz = -float(hmat[:, 2] @ force)
        t1mat = d.xmat[bodies["T1"]].reshape(3, 3)
        oc_acc = np.zeros(6)
        mujoco.mj_objectAcceleration(m, d, mujoco.mjtObj.mjOBJ_SITE, self._oc, oc_acc, 0)
        t1_acc = np.zeros(6)
        mujoco.mj_objectAcceleration(m, d, mujoco.mjtObj.mjOBJ_BODY, bodies["T1"], t1_acc, 0)
        # the T1 body's own acceleration (its mass centre is its frame origin): against the prescribed one
        prescribed = self.motion.acceleration(t)
        tracking = float(np.max(np.abs((t1_acc[3:] + gvec)[[0, 2]] - prescribed[:2])))
        head_angle = _angle_y(hmat)
        if self._head_angle0 is None:
            self._head_angle0 = self._head_angle = head_angle
        elif math.isfinite(head_angle):
            head_angle = _unwrap(head_angle, self._head_angle)
        hq = float(d.qpos[self._head_qpos])
        values = {
            "t": t,
            "T1_x": float(d.qpos[self._qpos["T1_x"]]),
            "T1_z": float(d.qpos[self._qpos["T1_z"]]),
            "T1_rot_deg": math.degrees(float(d.qpos[self._qpos["T1_rot"]])),
            "head_rot_deg": math.degrees(head_angle - self._head_angle0),
            "head_omega": float(d.cvel[bodies["head"]][1]),
            "head_alpha": alpha,
            "head_ax": float(a_g[0]), "head_az": float(a_g[2]),
            "head_x_rel_T1": float(d.xipos[bodies["head"]][0] - d.xpos[bodies["T1"]][0]),
            "head_z_rel_T1": float(d.xipos[bodies["head"]][2] - d.xpos[bodies["T1"]][2]),
            "c0c2_rot_deg": math.degrees(hq),
            "c0c2_moment": float(head.upper_neck.moment(hq)),
            "Fx": fx, "Fz": fz, "My": -moment,
            "T1_ax_local": float(t1mat[:, 0] @ (t1_acc[3:] + gvec)),
            "OC_ax_local": float(t1mat[:, 0] @ (oc_acc[3:] + gvec)),
        }
        states = self.scene.states(native_laws=True)
        for (rot, f8, elements, gamma0), state in zip(self._level_keys, states, strict=True):
            values[rot] = math.degrees(state.gamma - gamma0)
            values[f8] = state.F8
            values.update(zip(elements, np.hypot(state.forces[:, 0], state.forces[:, 1]).tolist(), strict=True))
        reason = divergence(values)
        if reason is not None:
            return reason
        self._head_angle = head_angle
        if self.tracking is not None:
            self.tracking = max(self.tracking, tracking)
        self.validity.observe(t, states)
        if not self._keys:
            self._keys = list(values)
        self._rows.append(list(values.values()))
        return None

    def row_done(self, k: int, diverged: bool = False) -> bool:
        """After the steps to row ``k``: record it, or stop the run as diverged (MuJoCo's accelerations reset, or
        ``diverged``, or the row is not physics: :func:`divergence`); whether the run goes on."""
        d = self.scene.data
        reason = None
        if diverged or d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > 0:
            reason = "MuJoCo's accelerations diverged (it reset the state)"
        elif not np.all(np.isfinite(d.qpos)):
            reason = "non-finite positions"
        else:
            reason = self.record(float(self.rows[k]))
        if reason is not None:
            self.diverged, self.stopped_at, self.stop_reason = True, float(self.rows[k]), reason
            warnings.warn(f"impact run diverged at t = {self.rows[k]:.6g} s ({reason}): stopped; the rows before are "
                          f"kept", MjjointWarning, stacklevel=3)
            return False
        return True

    def result(self, wall: float) -> ImpactResult:
        """The run's :class:`ImpactResult` (``wall``: its stepping wall time [s]); warns where the C0–C2 moment
        left its tests' range."""
        self.arm(False)
        self.restore()
        if not self._rows:
            raise MjjointError("impact run recorded nothing")
        table = np.array(self._rows, dtype=float)
        columns = {k: table[:, i].copy() for i, k in enumerate(self._keys)}
        neck = self.head.upper_neck
        rows = int(columns["t"].size)
        notes = []
        if self.start_omega2 < 0.0:
            notes.append(RangeNote(f"the static start is an unstable equilibrium (its slowest mode has omega^2 = "
                                   f"{self.start_omega2:.3g} 1/s^2 < 0): the neck does not rest there",
                                   kind="unstable_start", subject="static start", time=0.0, value=self.start_omega2,
                                   limit=0.0, unit="1/s^2"))
        moment, t = np.abs(columns["c0c2_moment"]), columns["t"]
        beyond = moment > neck.tested_moment
        hinge = None
        if np.any(beyond):  # from its first exceedance: a horizon (mjjoint.impact.validity)
            i, peak = int(np.argmax(beyond)), int(np.argmax(moment))
            hinge = RangeNote(f"C0-C2 moment {moment[i]:.4g} N m at t = {t[i]:.4g} s exceeds the "
                              f"{neck.tested_moment:g} N m of its tests (Nightingale et al. 2002): the bilinear "
                              f"curve is extrapolated from there (peak {moment[peak]:.3g} N m at {t[peak]:.4g} s)",
                              kind="extrapolated", subject="C0-C2 moment", time=float(t[i]), value=float(moment[i]),
                              limit=neck.tested_moment, unit="N m", count=int(np.count_nonzero(beyond)), steps=rows)
            notes.append(hinge)
        validity = self.validity.validity()
        if hinge is not None:
            validity.add(hinge)
        if self.diverged:
            validity.stop(self.stopped_at, self.stop_reason)
        for note in notes:
            warnings.warn(note, RangeWarning, stacklevel=3)
        notes = [n for n in notes if n is not hinge]  # the hinge's is among the validity's notes now
        if validity.notes or notes:
            warnings.warn(validity.summary_line(also=notes), RangeWarning, stacklevel=3)
        notes += validity.notes
        return ImpactResult(columns, self.timestep, self.integrator, self.steps, wall, self.diverged, self.stopped_at,
                            self.stop_reason, self.start_residual, self.tracking, self.start_omega2, notes,
                            tuple(self.scene.chain.level_names), validity)


def run_impact(scene: Scene, pulse: Pulse, *, timestep: float = DEFAULT_TIMESTEP, integrator: str = "RK4",
               duration: float | None = None, drive: str = "base", progress=None) -> ImpactResult:
    """Simulate ``scene`` (a head–neck scene; its tissue forces are the model's engine plugin) under ``pulse``.

    Parameters
    ----------
    scene : Scene
    pulse : Pulse
    timestep : float
        MuJoCo time step [s]; each pulse interval gets a whole number of steps.
    integrator : {"RK4", "Euler", "implicitfast"}
    duration : float, optional
        Stop after this time [s] (default: the pulse's last row).
    drive : {"base", "callback", "inertial"}
        ``base`` (default): T1 moves with the pulse, driven by the engine plugin from the scene's pulse table (no
        Python in the step; a scene without room for the pulse falls back to the callback). ``callback``: the same
        drive from MuJoCo's control callback in Python at every stage (the reference the table is tested against).
        ``inertial``: T1 stays, and the pulse's translation acts on every moving body as its d'Alembert force
        −m a(t) at its mass centre (the same motion seen from T1's translating frame; a cross-check of the driven
        base; only for pulses without rotation; accelerations and loads of the outputs are then relative to T1's
        frame).
    progress : callable, optional
        Called with the number of rows done.

    Raises
    ------
    InputError
        If the scene is not a head–neck scene.
    ConvergenceError
        If no static start is found.
    """
    case = ImpactCase(scene, pulse, timestep=timestep, integrator=integrator, duration=duration, drive=drive)
    m, d = scene.model, scene.data
    wall0 = time.perf_counter()
    try:
        case.arm()
        with _control_callback(case.callback):
            for k in range(1, len(case.rows)):
                n, m.opt.timestep = case.steps_to(k)
                mujoco.mj_step(m, d, n)  # n steps in one call (no Python between them)
                case.steps += n
                if not case.row_done(k):
                    break
                if progress is not None:
                    progress(k + 1)
    except BaseException:
        case.restore()
        raise
    finally:
        case.arm(False)
    return case.result(time.perf_counter() - wall0)
