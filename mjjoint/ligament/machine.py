"""The ligament tensile test in MuJoCo: one element tendon in a virtual test machine.

The scene mirrors the MTS machine of Chapter III (Fig. 3.10): a fixed clamp (site
``clamp`` on the world) and a crosshead (body ``crosshead``) on a slide joint along
MuJoCo X, holding the grip (site ``grip``) at the gauge length (the Appendix C initial
set) from the clamp. One spatial tendon, ``elem1``, runs clamp → grip and carries the
law's parameters as an mjjoint scene does (:mod:`mjjoint.scene.params`): numeric
``mjjoint_options`` (schema version, axial element model, the velocity form, the slack
switch, no native springs) and a ``tendon_user`` row (id, κ, A1..A5 in SI, the slack
rule, L0 = the gauge length), and declares the engine plugin ``mjjoint.tissue``. So the force on
the crosshead comes from the project's compiled tissue law (``mjjoint/engine/native/tissue.c``,
run by the plugin) and nothing else: no native spring, damper or actuator is in the scene.

The crosshead is displacement-controlled, as the MTS actuator was: for each sample the
slide's position and velocity are set to the pulse's ``κ x(t)`` and ``κ v(t)``,
:func:`mujoco.mj_forward` runs the plugin, and the load cell reads the tendon
tension ``P = −κ qfrc_passive / J`` (``J = ∂L/∂q = 1`` along the slide).
:func:`law_deviation` compares it with :class:`mjjoint.law.tissue.TissueLaw` on the same
samples (DESIGN.md §5's relative measure).

A specimen may instead follow the ligament law through failure (:class:`mjjoint.law.failure.FailureLaw`, SI;
MODEL.md §18): its tendon row then carries the law block (:data:`mjjoint.scene.params.LAW`), the plugin keeps its
damage state ``x_max`` in its own state, and every sample is an accepted state (its deflection is committed after
it, :func:`mjjoint.engine.state.commit_damage`), so that a pull past failure stays failed on unloading and
reloading. :func:`failure_forces` is the law module's own forces along the same history, the damage carried from
sample to sample, the strain rate the crosshead's over the gauge length.

Examples
--------
>>> from mjjoint.law.constants import TABLE_4_1
>>> from mjjoint.ligament.tensile import pulse_of, simulate
>>> law = TissueLaw(TABLE_4_1[184].constants, form="x_xdot")
>>> rec = simulate(law, pulse_of(184), samples=51)
>>> law_deviation(law, machine_record(law, rec, gauge_length=0.159)) < 1e-12
True
"""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from mjjoint import units as _units
from mjjoint.engine import state as tissue
from mjjoint.errors import InputError
from mjjoint.law.failure import FailureLaw
from mjjoint.law.tissue import DEFAULT_FORM, TissueLaw
from mjjoint.ligament.records import Record
from mjjoint.scene import params
from mjjoint.scene.build import add_tissue_plugin
from mjjoint.scene.configure import Options, options_row
from mjjoint.scene.params import FORM_CODE, SLACK_CODE, U

__all__ = ["FAILURE_TURNS", "TENDON", "TestMachine", "build_machine", "failure_forces", "failure_pulls",
           "law_deviation", "machine_record"]

Specimen = TissueLaw | FailureLaw
"""A specimen's law: Eq 2.1 (any unit system) or the law through failure (SI)."""

FloatArray = NDArray[np.float64]

TENDON = f"{params.TENDON_PREFIX}1"
"""Name of the specimen's tendon."""
_CROSSHEAD_MASS = 0.1  # kg; irrelevant to the displacement-controlled test, but MuJoCo needs one


def _options_row(law: Specimen) -> list[float]:
    """``mjjoint_options`` of the machine (:data:`mjjoint.scene.params.OPTIONS`): axial, no native springs (a law
    through failure: the velocity term on, which gives it its strain rate)."""
    if isinstance(law, FailureLaw):
        return options_row(Options("axial", True, DEFAULT_FORM, False), native_elastic=False)
    if law.form not in FORM_CODE:
        raise InputError("form", f"a velocity form the engine implements, one of {tuple(FORM_CODE)}",
                         law.form)
    options = Options("axial", law.form != "off", law.form if law.form != "off" else DEFAULT_FORM, law.slack)
    return options_row(options, native_elastic=False)


def _tendon_row(law: Specimen, gauge_length: float) -> list[float]:
    """The ``tendon_user`` row (:data:`mjjoint.scene.params.USER`, then :data:`~mjjoint.scene.params.LAW` for a
    law through failure) of the specimen, SI."""
    if isinstance(law, FailureLaw):
        row = np.zeros(params.NUSER_LAW)
        row[U["id"]], row[U["kappa"]], row[U["L0"]] = 1.0, 1.0, gauge_length
        params.write_law(row, law)
        return row.tolist()
    row = np.zeros(params.NUSER)
    row[U["id"]] = 1.0
    row[U["kappa"]] = law.kappa
    row[U["A1"]:U["A5"] + 1] = law.constants
    rule = law.slack_rule
    if rule is not None:
        row[U["slack_mode"]] = SLACK_CODE[rule.mode]
        row[U["slack_x"]] = rule.x_off if rule.mode == "root" else rule.x_lo
        row[U["slack_p"]] = 0.0 if rule.mode == "root" else rule.p_lo
    row[U["L0"]] = gauge_length
    return row.tolist()


def build_machine(law: Specimen, gauge_length: float) -> mujoco.MjModel:
    """Compile the test machine holding one specimen with ``law``.

    Parameters
    ----------
    law : TissueLaw or FailureLaw
        The specimen's Eq 2.1 law (any unit system; converted to SI; its form must be
        one the engine implements: ``off``, ``x_xdot``, ``dissipative``), or its law through failure (SI).
    gauge_length : float
        Clamp-to-grip distance at ``x = 0`` (the Appendix C initial set), in the
        law's length unit; the tendon's rest length L0.

    Returns
    -------
    mujoco.MjModel
    """
    if not (np.isfinite(gauge_length) and gauge_length > 0.0):
        raise InputError("gauge_length", "a positive length", gauge_length)
    failure = isinstance(law, FailureLaw)
    si = law if failure else law.to_units(_units.SI)
    length = float(gauge_length if failure else _units.length(gauge_length, law.units, _units.SI))
    spec = mujoco.MjSpec()
    spec.modelname = "ligament_test_machine"
    spec.option.gravity = [0.0, 0.0, 0.0]
    spec.nuser_tendon = params.NUSER_LAW if failure else params.NUSER
    add_tissue_plugin(spec)
    spec.add_numeric(name="mjjoint_options", data=_options_row(si))
    spec.worldbody.add_site(name="clamp", pos=[0.0, 0.0, 0.0])
    head = spec.worldbody.add_body(name="crosshead", pos=[length, 0.0, 0.0])
    head.mass = _CROSSHEAD_MASS
    head.inertia = [1e-6, 1e-6, 1e-6]
    head.explicitinertial = True
    head.add_joint(name="crosshead", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1.0, 0.0, 0.0])
    head.add_site(name="grip", pos=[0.0, 0.0, 0.0])
    ten = spec.add_tendon(name=TENDON)
    ten.wrap_site("clamp")
    ten.wrap_site("grip")
    ten.userdata = _tendon_row(si, length)
    return spec.compile()


class TestMachine:
    """A compiled machine with one specimen; :meth:`load` runs a deflection history.

    Parameters
    ----------
    law : TissueLaw or FailureLaw
        The specimen's law; deflections, velocities and loads are in its units (SI for a law through failure,
        whose damage state the machine carries from sample to sample).
    gauge_length : float
        See :func:`build_machine`.
    """

    __test__ = False  # not a pytest test class

    def __init__(self, law: Specimen, gauge_length: float) -> None:
        self.law = law
        self.model = build_machine(law, gauge_length)
        self.data = mujoco.MjData(self.model)
        self.failure = isinstance(law, FailureLaw)
        self.kappa = 1 if self.failure else law.kappa
        self._x_si = 1.0 if self.failure else _units.length(1.0, law.units, _units.SI)
        self._f_si = 1.0 if self.failure else _units.force(1.0, law.units, _units.SI)

    def load(self, x: ArrayLike, v: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Load-cell force and the plugin's deflection for each sample.

        Parameters
        ----------
        x, v : array_like, shape (n,)
            Deflection and its velocity, in the law's units.

        Returns
        -------
        F : ndarray, shape (n,)
            Tendon tension in the law's force unit.
        x_engine : ndarray, shape (n,)
            The deflection the plugin computed from the tendon length (law's units).
        """
        x = np.asarray(x, dtype=float)
        v = np.broadcast_to(np.asarray(v, dtype=float), x.shape)
        m, d = self.model, self.data
        kappa = self.kappa
        out = np.empty(x.shape)
        x_engine = np.empty(x.shape)
        slots = tissue.slots(m, d)  # the plugin's state: x_now of the first element slot
        for k in range(x.size):
            d.qpos[0] = kappa * x.flat[k] * self._x_si
            d.qvel[0] = kappa * v.flat[k] * self._x_si
            mujoco.mj_forward(m, d)
            jac = d.ten_J[m.ten_J_rowadr[0]]  # the tendon's one non-zero: dL/dq of the slide
            out.flat[k] = -kappa * d.qfrc_passive[0] / jac / self._f_si
            x_engine.flat[k] = slots[0, tissue.X_NOW.start] / self._x_si
            if self.failure:  # the sample is an accepted state: its deflection enters the damage state
                tissue.commit_damage(m, d)
        return out, x_engine


FAILURE_TURNS = (0.0, 1.6, 0.3, 1.3, 0.0)
"""The turning points of :func:`failure_pulls`, in multiples of the failure deflection: pulled past failure,
unloaded, reloaded (still past failure), unloaded."""


def failure_pulls(law: FailureLaw, duration: float, samples: int = 2001) -> tuple[FloatArray, FloatArray, FloatArray]:
    """A displacement history through failure and back (SI): times, deflections and their exact rates, a half cosine
    between each two of :data:`FAILURE_TURNS` (times ``x_f``), the turns equally spaced over ``duration``."""
    turns = np.array(FAILURE_TURNS) * law.failure_deflection
    s = np.linspace(0.0, len(turns) - 1.0, samples)
    k = np.minimum(s.astype(int), len(turns) - 2)
    phase = s - k
    a, b = turns[k], turns[k + 1]
    x = a + (b - a) * 0.5 * (1.0 - np.cos(np.pi * phase))
    v = (b - a) * 0.5 * np.pi * np.sin(np.pi * phase) * (len(turns) - 1.0) / duration
    return s * duration / (len(turns) - 1.0), x, v


def failure_forces(law: FailureLaw, x: ArrayLike, v: ArrayLike, gauge_length: float) -> FloatArray:
    """The law module's forces along a deflection history (SI), the damage state ``x_max`` carried from sample to
    sample (0 before the first; MODEL.md §18) and the strain rate ``v / gauge_length``: what the machine must read."""
    x = np.asarray(x, dtype=float)
    before = np.maximum.accumulate(np.concatenate([[0.0], x[:-1]]))
    return law.force(x, before, np.asarray(v, dtype=float) / gauge_length)


def machine_record(law: TissueLaw, record: Record, *, gauge_length: float) -> Record:
    """The record of the same test run in the MuJoCo machine (the record's ``t``, ``x``, ``xdot``).

    Raises
    ------
    InputError
        If the record carries no ``xdot`` (the machine is driven in position and velocity).
    """
    if record.xdot is None:
        raise InputError("xdot", "the deflection velocity of the record (the crosshead's drive)")
    f, _ = TestMachine(law, gauge_length).load(record.x, record.xdot)
    return Record(record.test, record.t, record.x, f, record.xdot)


def law_deviation(law: TissueLaw, record: Record) -> float:
    """DESIGN.md §5's relative deviation of a record's load from ``law`` on its samples.

    ``max |F − P(x, ẋ)|`` over the record, divided by the range of ``P`` (by
    ``max |P|`` where the range is below 1e-3 of it).
    """
    if record.xdot is None:
        raise InputError("xdot", "the deflection velocity of the record")
    p = np.asarray(law.force(record.x, record.xdot), dtype=float)
    scale = float(np.ptp(p))
    if scale < 1e-3 * float(np.max(np.abs(p))):
        scale = float(np.max(np.abs(p)))
    dev = float(np.max(np.abs(record.F - p)))
    return dev / scale if scale > 0.0 else dev
