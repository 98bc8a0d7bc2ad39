"""An impact run: the head–neck scene (:mod:`mjjoint.scene.head_neck`) with T1 driven by a pulse.

MuJoCo integrates the whole scene (RK4 by default) with gravity on. The scene's drives (engine plugins with their own
actuators, :mod:`mjjoint.scene.drives`; MuJoCo evaluates them at every stage of every integrator) apply

* to T1's three driven joints: armature × the pulse's acceleration (:class:`mjjoint.impact.pulse.BaseMotion`, from
  the scene's pulse table, :func:`fill_pulse_table`), so T1 follows the pulse (the joints' armature,
  :data:`mjjoint.scene.head_neck.BASE_ARMATURE`, makes the neck's reaction negligible; the tracking error is part of
  the result, ``base_tracking``, None with a held T1);
* to each upper-neck hinge (the lumped C0–C2, or C0–C1 and C1–C2 with C1 a body): its curve moment
  (:class:`mjjoint.scene.head_neck.HingeLaw`), its damping and the preload that holds the bodies above it upright at
  rest (armed in the hinge drive's state).

Nothing is written into ``qfrc_applied``, ``xfrc_applied`` or ``userdata``: they stay the user's.

A muscled scene (docs/CHAIN.md §10) has no preloads: its muscles hold the head. Their controls are set in
``data.ctrl`` between the steps, held over each output interval (:mod:`mjjoint.impact.muscle_control`: the baselines
and the delayed stretch reflex); no control callback.

The run starts at rest in the engine's own static equilibrium under gravity with T1 held (Newton's method on the
neck's and the head's degrees of freedom, the same at every time step: :mod:`mjjoint.impact.start`), then samples the
state at the pulse's times, judging every sample against the model's range (:mod:`mjjoint.impact.validity`). A
sample's accelerations and facet forces are the rigid facets' at MuJoCo's state
(:func:`mjjoint.engine.exact_facets.exact_outputs`, docs/MODEL.md §17.4), not MuJoCo's soft constraint's, which miss
them by a fixed fraction of the facets' J̇q̇ at a step's end; the state itself is MuJoCo's.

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

from mjjoint.engine.dynamic import INTEGRATORS
from mjjoint.engine.exact_facets import ExactFacets, exact_outputs
from mjjoint.engine.facet_switch import stepping
from mjjoint.engine.level_states import LevelStates
from mjjoint.engine.scene import Scene
from mjjoint.errors import InputError, MjjointError, MjjointWarning
from mjjoint.impact.muscle_control import START_ITERATIONS, MuscleControl
from mjjoint.impact.pulse import BaseMotion, Pulse, output_rows
from mjjoint.impact.start import set_softness, solve_static_start
from mjjoint.impact.step_bound import DampingRate, bounded_step
from mjjoint.impact.validity import Validity, ValidityTracker
from mjjoint.layout import LAYOUT
from mjjoint.scene.drives import arm_hinge, hinge_instance
from mjjoint.scene.head_neck import (
    BASE_JOINTS,
    C1_JOINT,
    HEAD_BODY,
    HEAD_JOINT,
    OC_SITE,
    PULSE_ROW,
    PULSE_TABLE,
    PULSE_TABLE_HEADER,
    Head,
    HingeLaw,
    read_head,
)
from mjjoint.units import STANDARD_GRAVITY
from mjjoint_reference.quasistatic.history import RangeNote

__all__ = ["ACCURACY_BASIS", "DEFAULT_SETTING", "DEFAULT_TIMESTEP", "DIVERGED_ACCELERATION_G",
           "DIVERGED_HEAD_ROTATION_DEG", "DIVERGED_ROTATION_DEG", "DRIVES", "FIXED_SETTING", "PRECISE_SETTING",
           "SETTINGS", "SOLVER_TOLERANCE", "ImpactCase", "ImpactResult", "RangeWarning", "Setting", "divergence",
           "fill_pulse_table", "idle_stages", "measured_setting", "pulse_table_capacity", "run_impact", "setting_for",
           "setting_name", "step_case"]

DEFAULT_TIMESTEP = 1e-5
"""MuJoCo time step of :func:`run_impact` [s] (its convergence: docs/VALIDATION.md, the NBDL section): the precise
setting (:data:`PRECISE_SETTING`)."""


@dataclass(frozen=True)
class Setting:
    """An integrator and time step of impact runs with the accuracy it is stated to meet and its measured deviation.

    Measured by ``benchmarks/impact_precision.py``: the largest deviation from the dynamic reference
    (:mod:`mjjoint_reference.head_neck.head_neck`) over every output column, as a fraction of the column's range
    (floored by the head's scales, DESIGN.md §5), in the NBDL 15 g impact of ``assets/head_neck.xml``.
    """

    integrator: str
    timestep: float
    accuracy: float
    """The accuracy stated (a fraction of range): at least the measured deviation."""
    measured: float
    """The measured deviation over the whole 299 ms (the benchmark's window; past the validity horizon, ~80 ms, it is
    still the engine's numerical deviation from the same equations)."""
    measured_valid: float
    """The measured deviation over 0–80 ms (the rows before the validity horizon)."""
    safety: float | None = None
    """None: every step is ``timestep``. A fraction: each output interval's step follows RK4's stability bound at the
    row's state, ``min(timestep, safety · bound)`` (:mod:`mjjoint.impact.step_bound`); ``timestep`` is then the
    largest step."""

    @property
    def name(self) -> str:
        return setting_name(self.integrator, self.timestep, self.safety)

    def as_dict(self) -> dict:
        return {"setting": self.name, "stated_accuracy": self.accuracy, "measured_deviation": self.measured,
                "measured_deviation_0_80ms": self.measured_valid, "basis": ACCURACY_BASIS}


def setting_name(integrator: str, timestep: float, safety: float | None = None) -> str:
    """How the summary names a setting: ``RK4 1.4e-05 s``, or with a step safety ``RK4 <= 6e-05 s at 0.8 x its
    stability bound``."""
    if safety is None:
        return f"{integrator} {timestep:g} s"
    return f"{integrator} <= {timestep:g} s at {safety:g} x its stability bound"


ACCURACY_BASIS = ("largest |engine - dynamic reference| / range (floored, DESIGN.md §5) over every column of the "
                  "whole 299 ms NBDL 15 g impact of assets/head_neck.xml (benchmarks/impact_precision.py, against its "
                  "cached reference)")
"""What a :class:`Setting`'s accuracy is measured on."""

PRECISE_SETTING = Setting("RK4", DEFAULT_TIMESTEP, 1e-4, 6.83e-6, 1.35e-6)
"""RK4 at 1e-5 s: today's settings, those of :func:`run_impact` and of the ``--reference`` cross-check (its bound
1e-4)."""
FIXED_SETTING = Setting("RK4", 1.4e-5, 1e-3, 1.33e-5, 2.04e-6)
"""The fastest fixed step within 1e-3 of range over the whole 299 ms that stays so under 0.8 and 1.2 times the pulse
(``benchmarks/impact_precision.py``, docs/VALIDATION.md §7 "Work and precision"): RK4 at 1.4e-5 s (36 steps a 0.5 ms
row) measures 1.3e-5 (an anterior longitudinal ligament past the horizon: RK4's truncation error; 1.07e-5 at
1.25e-5 s, 6.8e-6 at 1e-5 s, 2.5e-6 at 5e-6 s), and 1.1e-5 and 1.2e-5 from RK4 at 5e-6 s at 0.8 and 1.2 times the
pulse. It is the last step of the diagram below the stability edge of the folded neck past the validity horizon: at
1.45e-5 s a posterior arch ligament's force rings under 1.2 times the pulse (0.29 of range; 1.5e-5 s 0.59), at 2e-5 s
under the mean pulse (0.84). Semi-implicit Euler, implicitfast, implicit and discrete measure 1.1e-3 even at 5e-6 s
(first order), every fixed step diverges from 5e-5 s on. The default before the bounded step; impact sweeps' steps
are fixed."""
DEFAULT_SETTING = Setting("RK4", 1e-4, 1e-3, 5.45e-5, 2.61e-5, safety=0.8)
"""``mjjoint impact``'s default: the fastest setting within 1e-3 of range over the whole 299 ms that stays so under 0.8
and 1.2 times the pulse (``benchmarks/impact_precision.py``, docs/VALIDATION.md §7 "Work and precision"): RK4 with
each output interval's step at most 0.8 × its stability bound at the row's state and at most 1e-4 s
(:mod:`mjjoint.impact.step_bound`): 1e-4 s (5 steps a 0.5 ms row) where the neck is soft, down to ≈ 1.2e-5 s where a
ligament's damping is stiff in the folded neck; 9568 steps over the 299 ms against the fixed step's 21528
(:data:`FIXED_SETTING`). It measures 5.5e-5 over the whole run (a disc past the horizon), 2.6e-5 over 0–80 ms (the
head's z acceleration: RK4's truncation error at the long early steps), and 5.7e-5 and 2.2e-5 from RK4 at 5e-6 s at
0.8 and 1.2 times the pulse. The accuracy stated for other pulses is 1e-3."""
SETTINGS = (DEFAULT_SETTING, FIXED_SETTING, PRECISE_SETTING)
"""The measured settings, fastest first."""


def setting_for(accuracy: float) -> Setting:
    """The fastest of :data:`SETTINGS` within ``accuracy`` (a fraction of range).

    Raises
    ------
    InputError
        If no measured setting is that accurate.
    """
    fitting = [s for s in SETTINGS if s.accuracy <= accuracy]
    if not (math.isfinite(accuracy) and fitting):
        best = min(SETTINGS, key=lambda s: s.accuracy)
        raise InputError("--accuracy", f"a fraction of range >= {best.accuracy:g} (the most accurate measured setting, "
                         f"{best.name}; a finer one: --timestep/--integrator, unmeasured)", accuracy)
    return fitting[0]


def measured_setting(integrator: str, timestep: float, safety: float | None = None) -> Setting | None:
    """The measured setting of ``integrator`` at ``timestep`` and step ``safety`` (:data:`SETTINGS`), None if it is
    not one."""
    return next((s for s in SETTINGS if (s.integrator, s.timestep, s.safety) == (integrator, timestep, safety)), None)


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

DRIVES = tuple(LAYOUT["PULSE_MODE"])
"""How T1's motion is imposed (:func:`run_impact`): the pulse table's modes (layout.h ``MJJ_PULSE_MODE``), "base" and
"inertial"."""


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
    step_safety: float | None = None
    """None: every step was ``timestep``; a fraction: the steps followed RK4's stability bound at that fraction of it,
    ``timestep`` the largest (:class:`Setting`)."""


def _dofs(m: mujoco.MjModel, names) -> np.ndarray:
    return np.array([m.jnt_dofadr[m.joint(n).id] for n in names])


def _angle_y(mat: np.ndarray) -> float:
    return math.atan2(mat[0, 2], mat[0, 0])


def _dot3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row by row the dot products of two (n, 3) arrays."""
    return a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1] + a[:, 2] * b[:, 2]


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
              duration: float | None, step_safety: float | None) -> Head:
    head: Head | None = read_head(scene.model)
    if head is None:
        raise InputError("scene", "a head-neck scene (mjjoint chain of a description with a 'head', docs/CHAIN.md §8)",
                         "a scene without a head")
    if integrator not in INTEGRATORS:
        raise InputError("integrator", f"one of {tuple(INTEGRATORS)}", integrator)
    if not timestep > 0:
        raise InputError("timestep", "a positive time step [s]", timestep)
    if step_safety is not None and not (integrator == "RK4" and 0.0 < step_safety <= 1.0):
        raise InputError("step_safety", "a fraction of RK4's stability bound in (0, 1] (with integrator RK4), or None "
                         "(fixed steps)", f"{step_safety} with {integrator}")
    if duration is not None and not (math.isfinite(duration) and duration >= 0.0):
        raise InputError("duration", f"a time >= 0 [s] (0: the static start only; the pulse ends at "
                         f"{pulse.t[-1]:g} s)", duration)
    if drive not in DRIVES:
        raise InputError("drive", f"one of {DRIVES}", drive)
    if drive == "inertial" and np.any(pulse.theta != 0.0):
        raise InputError("drive", "a pulse without rotation for drive='inertial'", "theta != 0")
    return head


def pulse_table_capacity(model: mujoco.MjModel, name: str = PULSE_TABLE) -> int:
    """How many pulse rows the model's pulse table ``name`` (:data:`mjjoint.scene.head_neck.PULSE_TABLE`; a neck
    attached into another model: with its prefix) holds; 0 without one."""
    if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, name) < 0:
        return 0
    return max(0, (model.numeric(name).data.size - PULSE_TABLE_HEADER) // PULSE_ROW)


def fill_pulse_table(model: mujoco.MjModel, motion: BaseMotion, drive: str = "base",
                     name: str = PULSE_TABLE) -> np.ndarray | None:
    """The model's pulse table (:data:`mjjoint.scene.head_neck.PULSE_TABLE`, a writable view) filled for
    ``motion`` in mode ``drive`` (:data:`DRIVES`) and unarmed; None if the model has none or the pulse has more rows
    than it holds. ``name``: the table's name (a neck attached into another model: with its prefix,
    :func:`mjjoint.scene.attach.attach`).

    The rows are :meth:`BaseMotion.table`'s: the scene's ``mjjoint.pulse`` drive evaluates from them what
    :meth:`BaseMotion.acceleration` gives, with the same arithmetic.
    """
    capacity = pulse_table_capacity(model, name)
    t, accel = motion.table()
    if capacity == 0 or len(t) > capacity:
        return None
    tab = model.numeric(name).data
    tab[:] = 0.0
    head = {"armed": 0.0, "rows": len(t), "mode": LAYOUT["PULSE_MODE"].index(drive)}
    tab[:PULSE_TABLE_HEADER] = [head[k] for k in LAYOUT["PULSE_TABLE_HEAD"]]
    tab[PULSE_TABLE_HEADER:PULSE_TABLE_HEADER + len(t)] = t
    body = PULSE_TABLE_HEADER + capacity
    order = [("a_X", "a_Z", "c2", "c3").index(k) for k in LAYOUT["PULSE_ROW"]]  # table()'s columns, layout.h's order
    tab[body:body + accel.size] = accel[:, order].ravel()
    return tab


def _saved_options(m: mujoco.MjModel) -> dict:
    """What an :class:`ImpactCase` changes in its scene's model, to give back (:meth:`ImpactCase.restore`)."""
    return {"timestep": m.opt.timestep, "integrator": m.opt.integrator, "tolerance": m.opt.tolerance,
            "disableflags": m.opt.disableflags, "eq_solref": m.eq_solref.copy(),
            "tendon_solref_lim": m.tendon_solref_lim.copy()}


def idle_stages(m: mujoco.MjModel) -> int:
    """MuJoCo's disable flags (``mjtDisableBit``) of the pipeline stages that have nothing to compute in ``m``:
    collision (``mjDSBL_CONTACT``) where no two geoms can collide (every geom's ``contype`` or every geom's
    ``conaffinity`` 0, no explicit pair, no flex), as in the head–neck scenes, whose bones are drawn, not
    collided (their facets are equality constraints or tendon limits). Skipping a stage with nothing to do leaves
    every result as it is, to the bit (``tests/impact/test_settings.py``), and saves its broad phase over the
    scene's geoms at each Runge–Kutta stage (docs/PERFORMANCE.md)."""
    collides = m.ngeom and np.any(m.geom_contype != 0) and np.any(m.geom_conaffinity != 0)
    return 0 if (collides or m.npair or m.nflex) else int(mujoco.mjtDisableBit.mjDSBL_CONTACT)


class ImpactCase:
    """One impact run set up and at rest: stepped row by row (by :func:`run_impact`, or on native threads by
    :mod:`mjjoint.impact.batch`), recorded at the pulse's rows, and turned into an :class:`ImpactResult`.

    The constructor does :func:`run_impact`'s set-up (its parameters): the model's options (given back by
    :meth:`result`, or at once where the set-up fails: the caller's model is left as it was), the scene's pulse
    table filled in the drive's mode (:func:`fill_pulse_table`; :meth:`arm` hands it to the scene's pulse drive:
    the step without Python), the upper-neck hinges' drives armed with their preloads, the static start with T1 held,
    T1's initial velocity (``drive="base"``), row 0's record.
    """

    def __init__(self, scene: Scene, pulse: Pulse, *, timestep: float = DEFAULT_TIMESTEP, integrator: str = "RK4",
                 duration: float | None = None, drive: str = "base", step_safety: float | None = None):
        head = _validate(scene, pulse, timestep, integrator, drive, duration, step_safety)
        self.step_safety = step_safety
        self._damping = None if step_safety is None else DampingRate(scene.model)
        """The damping's rate at each row (:mod:`mjjoint.impact.step_bound`), with a step that follows it."""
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
        m.opt.disableflags |= idle_stages(m)
        base = _dofs(m, BASE_JOINTS)
        joints = (HEAD_JOINT,) if head.upper_neck.lumped else (HEAD_JOINT, C1_JOINT)
        self.muscle_control = MuscleControl.of(m)
        """The muscles' controls (None: a scene without muscles), set between steps (no callback)."""
        hinges = list(zip(joints, head.preloads, strict=True))
        free = np.setdiff1d(np.arange(m.nv), base)
        self.motion = motion = BaseMotion(pulse)
        self.rows = output_rows(pulse.t, duration)
        self.table = fill_pulse_table(m, motion, drive)
        if self.table is None:
            raise InputError("pulse", f"a pulse of at most the scene's pulse table's {pulse_table_capacity(m)} rows",
                             f"{len(pulse.t)} rows")
        self._hinges = [(hinge_instance(joint), preload) for joint, preload in hinges]
        scene.reset()  # the hinges' drives disarmed, T1's pulse table unarmed
        self._arm_hinges(True)  # the upper neck's hinges act from the static start on
        d.time = 0.0
        for activation, share in (self.muscle_control.start_path() if self.muscle_control is not None
                                  else [(None, 1.0)]):
            if activation is not None:  # the muscles take the head's weight over from the preloads in steps
                self.muscle_control.rest(d, activation)
                self._hinges = [(hinge_instance(joint), share * preload) for joint, preload in hinges]
                self._arm_hinges(True)
            start = solve_static_start(scene, free, None, head.mass * float(np.linalg.norm(m.opt.gravity)),
                                       2 * timestep,  # the facets' solref: 2 dt (the start's: START_TIMECONST)
                                       **({} if activation is None else {"max_iter": START_ITERATIONS}))
        self.start_residual, self.start_omega2 = start.residual, start.omega2_min
        d.qvel[base] = motion.initial_velocity()
        self._bodies = {"head": m.body(HEAD_BODY).id, "T1": m.body(scene.chain.vertebrae[0]).id}
        self._oc = m.site(OC_SITE).id
        self._scratch = mujoco.MjData(m)
        """A spare data of the scene's model (the facets' J̇q̇ at each output row, :func:`exact_outputs`)."""
        self._facets: ExactFacets | None = None
        """The rigid facets' solve at the last recorded row's state (:meth:`_raw_row`), which the next interval's
        stability bound starts from (its rows' ``J`` and ``M⁻¹Jᵀ``: :meth:`steps_to`)."""
        self._qpos = {k: int(m.jnt_qposadr[m.joint(k).id]) for k in BASE_JOINTS}
        self._level_keys = [(f"L{k}.rot_deg", f"L{k}.F8", [f"L{k}.{e.name}" for e in level.joint.elements],
                             level.joint.gamma) for k, level in enumerate(scene.levels, start=1)]
        """Per level the output columns' names (``L<k>.rot_deg``, ``L<k>.F8``, ``L<k>.<element>``) and its home γ."""
        self._head_angle0: float | None = None
        self._gamma0 = [level.joint.gamma for level in scene.levels]
        self._row_qpos = [self._qpos["T1_x"], self._qpos["T1_z"], self._qpos["T1_rot"],
                          *(int(m.jnt_qposadr[m.joint(j).id]) for j, _ in hinges)]
        body, site = mujoco.mjtObj.mjOBJ_BODY, mujoco.mjtObj.mjOBJ_SITE
        self._accelerations = ((body, self._bodies["head"]), (site, self._oc), (body, self._bodies["T1"]))
        sizes = {"t": 1, "qpos": len(self._row_qpos), "head_angle": 1, "head_omega": 1, "acc_head": 6, "acc_oc": 6,
                 "acc_t1": 6, "hmat": 9, "t1mat": 9, "head_xipos": 3, "t1_xpos": 3, "gamma": len(scene.levels),
                 "F8": len(scene.levels), "elements": sum(len(keys[2]) for keys in self._level_keys)}
        ends = np.cumsum(list(sizes.values()))
        self._layout = {k: int(e - 1) if k in ("t", "head_angle", "head_omega") else slice(int(e - n), int(e))
                        for (k, n), e in zip(sizes.items(), ends, strict=True)}
        """Where each part of a raw row lies (:meth:`_raw_row`): an index for a scalar, a slice for a vector."""
        self._width = int(ends[-1])
        self._rows: list[np.ndarray] = []
        self.tracking: float | None = None if drive == "inertial" else 0.0
        self.steps = 0
        self.diverged, self.stopped_at, self.stop_reason = False, None, None
        self.validity = ValidityTracker(scene)
        reason = self.record(0.0)
        if reason is not None:
            raise MjjointError(f"impact run: the static start is not physics ({reason})")

    def restore(self) -> None:
        """Give the scene's model back the options the run set (time step, integrator, solver tolerance, disable
        flags, the facet constraints' solref) as they were before the case (idempotent). The pulse table keeps the
        pulse, disarmed (:meth:`arm`)."""
        m, saved = self.scene.model, self._saved
        m.opt.timestep, m.opt.integrator, m.opt.tolerance = saved["timestep"], saved["integrator"], saved["tolerance"]
        m.opt.disableflags = saved["disableflags"]
        m.eq_solref[:] = saved["eq_solref"]
        m.tendon_solref_lim[:] = saved["tendon_solref_lim"]

    def arm(self, on: bool = True) -> None:
        """Arm (or disarm) the scene's pulse table and the upper-neck hinges' drives: while armed, every forward
        evaluation of the scene's data applies them."""
        self.table[LAYOUT["PULSE_TABLE_HEAD"].index("armed")] = 1.0 if on else 0.0
        self._arm_hinges(on)

    def _arm_hinges(self, on: bool) -> None:
        """Arm (or disarm) the hinges' drives in the scene's data, with their preloads."""
        for instance, preload in self._hinges:
            arm_hinge(self.scene.model, self.scene.data, instance, preload, on)

    def steps_to(self, k: int) -> tuple[int, float]:
        """Steps and their length [s] from row ``k − 1`` to row ``k`` (a whole number of steps per interval): at most
        :attr:`timestep`, or with a step safety the stability bound's step at row ``k − 1``'s state (the scene's data
        forwarded there by its record; :func:`mjjoint.impact.step_bound.bounded_step`), the facets' ``solref`` then
        set to 2 × that step for the interval (the facets' softness follows the step, as in a fixed-step run; the
        static start is solved at 2 × :attr:`timestep`, the step where the neck is soft)."""
        span = self.rows[k] - self.rows[k - 1]
        if self._damping is None:
            n = max(1, round(span / self.timestep))
            return n, span / n
        bounded = bounded_step(self._damping(self.scene.data, self._facets), self.step_safety, self.timestep)
        n = max(1, math.ceil(span / bounded * (1.0 - 1e-12)))  # no step above the bounded one
        set_softness(self.scene.model, 2.0 * span / n)
        return n, span / n

    def record(self, t: float) -> str | None:
        """Add the output row of time ``t`` (the current state) to the columns, or, where it is not physics
        (:func:`divergence`), add nothing and say why.

        A row keeps what MuJoCo and the levels' states give (:meth:`_raw_row`); the columns are computed from all the
        rows at once (:meth:`_columns`). The row is judged by what :func:`divergence` judges: the angles and the head's
        acceleration, and finite inputs (every column is a finite product of them); a row that fails is turned into
        its columns and :func:`divergence` says why."""
        raw, states = self._raw_row(t)
        lay = self._layout
        head_angle = raw[lay["head_angle"]]
        if self._head_angle0 is None:
            self._head_angle0 = self._head_angle = head_angle
        elif math.isfinite(head_angle):
            head_angle = raw[lay["head_angle"]] = _unwrap(head_angle, self._head_angle)
        a_g = raw[lay["acc_head"]][3:] + self.scene.model.opt.gravity
        rotations = [math.degrees(g - g0) for g, g0 in zip(raw[lay["gamma"]], self._gamma0, strict=True)]
        if (not np.all(np.isfinite(raw)) or max(map(abs, rotations), default=0.0) > DIVERGED_ROTATION_DEG
                or abs(math.degrees(head_angle - self._head_angle0)) > DIVERGED_HEAD_ROTATION_DEG
                or abs(math.degrees(float(np.sum(raw[lay["qpos"]][3:])))) > DIVERGED_HEAD_ROTATION_DEG
                or math.hypot(a_g[0], a_g[2]) / STANDARD_GRAVITY > DIVERGED_ACCELERATION_G):
            reason = divergence({k: float(v[0]) for k, v in self._columns(raw[None, :]).items()})
            if reason is not None:
                return reason
        self._head_angle = head_angle
        self.validity.observe(t, states)
        self._rows.append(raw)
        if self.muscle_control is not None:
            self.muscle_control.record(t, self.scene.data)
        return None

    def _raw_row(self, t: float) -> tuple[np.ndarray, LevelStates]:
        """The current state's row of what the columns are computed from (:attr:`_layout`), and the levels' states
        (stacked: :meth:`mjjoint.engine.scene.Scene.level_states`)."""
        m, d = self.scene.model, self.scene.data
        bodies = self._bodies
        mujoco.mj_forward(m, d)
        raw = np.empty(self._width)
        lay = self._layout
        with exact_outputs(m, d, self._scratch) as self._facets:  # the rigid facets' accelerations and F8 here
            mujoco.mj_rnePostConstraint(m, d)
            for (kind, ident), part in zip(self._accelerations, ("acc_head", "acc_oc", "acc_t1"), strict=True):
                mujoco.mj_objectAcceleration(m, d, kind, ident, raw[lay[part]], 0)
            states = self.scene.level_states(native_laws=True)
        raw[0] = t
        raw[lay["qpos"]] = d.qpos[self._row_qpos]
        raw[lay["head_angle"]] = _angle_y(d.xmat[bodies["head"]].reshape(3, 3))
        raw[lay["head_omega"]] = d.cvel[bodies["head"]][1]
        raw[lay["hmat"]] = d.xmat[bodies["head"]]
        raw[lay["t1mat"]] = d.xmat[bodies["T1"]]
        raw[lay["head_xipos"]] = d.xipos[bodies["head"]]
        raw[lay["t1_xpos"]] = d.xpos[bodies["T1"]]
        raw[lay["gamma"]] = states.gamma
        raw[lay["F8"]] = states.F8
        raw[lay["elements"]] = np.hypot(states.forces[:, 0], states.forces[:, 1])
        return raw, states

    def _columns(self, raw: np.ndarray) -> dict[str, np.ndarray]:
        """The output columns of the rows ``raw`` (rows × :attr:`_layout`), all rows at once (SI, ``*_deg`` in deg;
        the module docstring's upper-neck loads)."""
        m, head, lay = self.scene.model, self.head, self._layout
        gvec = m.opt.gravity
        acc = raw[:, lay["acc_head"]]
        proper = acc[:, 3:]  # a_G − g (MuJoCo's cacc carries −g)
        a_g = proper + gvec
        alpha = acc[:, 1]
        hmat = raw[:, lay["hmat"]].reshape(-1, 3, 3)  # the head's axes (its inertia is diagonal in them)
        force = head.mass * proper  # F = m (a_G − g), world
        r_head = m.body_ipos[self._bodies["head"]]
        arm = hmat @ np.array([r_head[0], 0.0, r_head[2]])
        inertia = float(m.body_inertia[self._bodies["head"]][1])
        moment = inertia * alpha + (arm[:, 2] * force[:, 0] - arm[:, 0] * force[:, 2])  # I α + (r×F)_Y
        t1mat = raw[:, lay["t1mat"]].reshape(-1, 3, 3)
        qpos = raw[:, lay["qpos"]]
        hinge_columns = self._hinge_columns(qpos[:, 3:])
        xipos, xpos = raw[:, lay["head_xipos"]], raw[:, lay["t1_xpos"]]
        columns = {
            "t": raw[:, 0], "T1_x": qpos[:, 0], "T1_z": qpos[:, 1], "T1_rot_deg": np.degrees(qpos[:, 2]),
            "head_rot_deg": np.degrees(raw[:, lay["head_angle"]] - self._head_angle0),
            "head_omega": raw[:, lay["head_omega"]], "head_alpha": alpha,
            "head_ax": a_g[:, 0], "head_az": a_g[:, 2],
            "head_x_rel_T1": xipos[:, 0] - xpos[:, 0], "head_z_rel_T1": xipos[:, 2] - xpos[:, 2],
            **hinge_columns,
            "Fx": _dot3(hmat[:, :, 0], force), "Fz": -_dot3(hmat[:, :, 2], force), "My": -moment,
            "T1_ax_local": _dot3(t1mat[:, :, 0], raw[:, lay["acc_t1"]][:, 3:] + gvec),
            "OC_ax_local": _dot3(t1mat[:, :, 0], raw[:, lay["acc_oc"]][:, 3:] + gvec),
        }
        gammas, f8s, forces = raw[:, lay["gamma"]], raw[:, lay["F8"]], raw[:, lay["elements"]]
        e = 0
        for k, (rot, f8, elements, gamma0) in enumerate(self._level_keys):
            columns[rot] = np.degrees(gammas[:, k] - gamma0)
            columns[f8] = f8s[:, k]
            for name in elements:
                columns[name] = forces[:, e]
                e += 1
        return {k: np.ascontiguousarray(v, dtype=float) for k, v in columns.items()}

    def _hinge_columns(self, angles: np.ndarray) -> dict[str, np.ndarray]:
        """The upper neck's columns from its hinges' angles (rows × hinges, the head's first): ``c0c2_rot_deg`` (the
        O–C2 rotation: the lumped hinge's, or C0–C1's + C1–C2's) and ``c0c2_moment`` (the lumped hinge's curve
        moment, or C1–C2's: what the upper neck puts on C2), and with two joints ``c0c1_rot_deg``,
        ``c1c2_rot_deg``, ``c0c1_moment``, ``c1c2_moment``."""
        un = self.head.upper_neck
        if un.lumped:
            return {"c0c2_rot_deg": np.degrees(angles[:, 0]), "c0c2_moment": un.laws[0].moment(angles[:, 0])}
        m01, m12 = un.law("C0C1").moment(angles[:, 0]), un.law("C1C2").moment(angles[:, 1])
        return {"c0c2_rot_deg": np.degrees(angles[:, 0] + angles[:, 1]), "c0c2_moment": m12,
                "c0c1_rot_deg": np.degrees(angles[:, 0]), "c1c2_rot_deg": np.degrees(angles[:, 1]),
                "c0c1_moment": m01, "c1c2_moment": m12}

    def _tracking(self, columns: dict[str, np.ndarray], t1_acc: np.ndarray) -> float | None:
        """Largest |T1's acceleration − the pulse's| over the rows [m/s²] (None with a held T1): the T1 body's own
        acceleration (its mass centre is its frame origin) against the prescribed one."""
        if self.tracking is None:
            return None
        p = self.motion.pulse
        tc = np.minimum(np.maximum(columns["t"], 0.0), float(p.t[-1]))
        prescribed = np.column_stack([np.interp(tc, p.t, p.ax), -np.interp(tc, p.t, p.az)])
        measured = t1_acc[:, [3, 5]] + self.scene.model.opt.gravity[[0, 2]]
        return max(0.0, float(np.max(np.abs(measured - prescribed))))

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
        raw = np.array(self._rows)
        columns = self._columns(raw)
        self.tracking = self._tracking(columns, raw[:, self._layout["acc_t1"]])
        neck = self.head.upper_neck
        rows = int(columns["t"].size)
        notes = []
        if self.start_omega2 < 0.0:
            notes.append(RangeNote(f"the static start is an unstable equilibrium (its slowest mode has omega^2 = "
                                   f"{self.start_omega2:.3g} 1/s^2 < 0): the neck does not rest there",
                                   kind="unstable_start", subject="static start", time=0.0, value=self.start_omega2,
                                   limit=0.0, unit="1/s^2"))
        hinges = [n for n in (_extrapolated(columns, joint, neck.law(joint), rows) for joint in neck.joints)
                  if n is not None]  # from its first exceedance: a horizon (mjjoint.impact.validity)
        notes += hinges
        validity = self.validity.validity()
        for hinge in hinges:
            validity.add(hinge)
        if self.diverged:
            validity.stop(self.stopped_at, self.stop_reason)
        for note in notes:
            warnings.warn(note, RangeWarning, stacklevel=3)
        notes = [n for n in notes if all(n is not h for h in hinges)]  # the hinges' are among the validity's now
        if validity.notes or notes:
            warnings.warn(validity.summary_line(also=notes), RangeWarning, stacklevel=3)
        notes += validity.notes
        return ImpactResult(columns, self.timestep, self.integrator, self.steps, wall, self.diverged, self.stopped_at,
                            self.stop_reason, self.start_residual, self.tracking, self.start_omega2, notes,
                            tuple(self.scene.chain.level_names), validity, self.step_safety)


JOINT_LABELS = {"C0C2": "C0-C2", "C0C1": "C0-C1", "C1C2": "C1-C2"}
"""How the outputs name each upper-neck joint."""


def _extrapolated(columns: dict[str, np.ndarray], joint: str, law: HingeLaw, rows: int) -> RangeNote | None:
    """The ``extrapolated`` note of an upper-neck joint whose moment passes its tests' largest (None: it stays
    within): at its first exceedance, with its peak."""
    label = JOINT_LABELS[joint]
    moment, t = np.abs(columns[f"{joint.lower()}_moment"]), columns["t"]
    beyond = moment > law.tested_moment
    if not np.any(beyond):
        return None
    i, peak = int(np.argmax(beyond)), int(np.argmax(moment))
    return RangeNote(f"{label} moment {moment[i]:.4g} N m at t = {t[i]:.4g} s exceeds the {law.tested_moment:g} N m "
                     f"of its tests (Nightingale et al. O-C2 flexibility tests): its curve is extrapolated from there "
                     f"(peak {moment[peak]:.3g} N m at {t[peak]:.4g} s)",
                     kind="extrapolated", subject=f"{label} moment", time=float(t[i]), value=float(moment[i]),
                     limit=law.tested_moment, unit="N m", count=int(np.count_nonzero(beyond)), steps=rows)


def run_impact(scene: Scene, pulse: Pulse, *, timestep: float = DEFAULT_TIMESTEP, integrator: str = "RK4",
               duration: float | None = None, drive: str = "base", step_safety: float | None = None,
               progress=None) -> ImpactResult:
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
    drive : {"base", "inertial"}
        ``base`` (default): T1 moves with the pulse, driven by the scene's pulse drive from its pulse table (no
        Python in the step).
        ``inertial``: T1 stays, and the pulse's translation acts on every moving body as its d'Alembert force
        −m a(t) at its mass centre (the same motion seen from T1's translating frame; a cross-check of the driven
        base; only for pulses without rotation; accelerations and loads of the outputs are then relative to T1's
        frame).
    step_safety : float, optional
        With RK4: each output interval's step follows RK4's stability bound at the row's state, this fraction of it,
        at most ``timestep`` (:mod:`mjjoint.impact.step_bound`); default None: every step ``timestep``.
    progress : callable, optional
        Called with the number of rows done.

    Raises
    ------
    InputError
        If the scene is not a head–neck scene, or the pulse has more rows than its pulse table holds.
    ConvergenceError
        If no static start is found.
    """
    case = ImpactCase(scene, pulse, timestep=timestep, integrator=integrator, duration=duration, drive=drive,
                      step_safety=step_safety)
    return step_case(case, progress)


def step_case(case: ImpactCase, progress=None) -> ImpactResult:
    """Step a set-up case row by row to its end and return its result: each row's MuJoCo steps in one call, or, with
    facets that open (facet mode ``contact``), one step at a time with the facets switched between them
    (:class:`mjjoint.engine.facet_switch.FacetSwitch`). ``progress``: called with the number of rows done."""
    m = case.scene.model
    wall0 = time.perf_counter()
    try:
        case.arm()
        with stepping(case.scene) as (step, _):
            for k in range(1, len(case.rows)):
                n, m.opt.timestep = case.steps_to(k)
                step(n)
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
