"""Where an impact run leaves what the model can claim: range warnings and the validity horizon.

Judged at every recorded row of the run (:meth:`ValidityTracker.observe`, from the levels' engine states), once per
kind, channel and end of its range (below its lower end and above its upper end apart), with the first time, the
value and the limit (:class:`mjjoint_reference.quasistatic.history.RangeNote`, the
notes of ``mjjoint run``/``compare``, :mod:`mjjoint.check.notes`):

``untested``
    a law deflection (each Eq 2.1 channel: an element's x and y components in the component model, MODEL.md §5a)
    beyond the tested range its constants were fitted on: the element's ``tested_range`` where the scene states one,
    else, for a ligament, the paper's Appendix C range 0–0.05 in (:func:`mjjoint.law.constants.tested_range`, the
    reference's default), below its lower end as above its upper one, with the slack rule on or off (MODEL.md §5,
    "Tested range": between the slack point x_s < 0 and 0 a ligament still carries the fitted polynomial's force,
    extrapolated; the reference's range checks apply the same rule);
``off_branch``
    a law deflection beyond the rising branch of its law (MODEL.md §5c; below it only where the slack rule is off);
``failure``
    a ligament element's force beyond the mean failure force of its level's tests (:mod:`mjjoint.impact.failure`;
    Eq 2.1 elements);
``failed``
    a ligament element on the law through failure (MODEL.md §18) past its law's failure deflection: a failure the
    model describes (its damage is kept), where Eq 2.1 elements only leave their law's range;
``rotation``
    a level's rotation from home (its section 5.1 state, as the history's ``L<k>.rot_deg``) beyond
    :data:`LEVEL_ROTATION_LIMIT_DEG`;
``facet_tension``
    a level's facet force F8 < 0 (bilateral facets, facet mode ``equality``: the facets would separate);
``untested_rate``
    a ligament on the law through failure with a rate factor (MODEL.md §18, "Rate") stretched faster than its law
    as run stands for: its strain rate (the tendon's speed over its ``L0``, as the plugin's) beyond
    :data:`mjjoint.law.failure.RATE_CALIBRATED_UP_TO` (the tests' medium rate) where the scene's velocity term is on,
    beyond the law's quasi-static reference rate where it is off (the plugin then evaluates the quasi-static law);
``extrapolated``
    an upper-neck joint's moment (the lumped C0–C2 hinge's, or each of C0–C1 and C1–C2) beyond the moment its
    curve was tested to (:attr:`mjjoint.scene.head_neck.HingeLaw.tested_moment`: 2 N m for the lumped hinge of the
    Nightingale et al. 2002 means, 3.5 N m for the calibrated two-joint neck), noted by the run
    (:meth:`Validity.add`) from its first exceedance, per joint;
``facet_open``
    information, not a range warning: a level's facet open, its gap beyond :data:`FACET_OPEN_GAP` (unilateral
    facets, facet mode ``contact``: the facet-gap tendon off its limit, F8 = 0; the gap is the circles' separation
    along their centre line, :meth:`mjjoint.engine.scene.Level.facet_gap`), with the first time, the gap then and at
    how many rows.

**The validity horizon** (:attr:`Validity.valid_until`, :data:`HORIZON_KINDS`): the first recorded time at which a
law is beyond its rising branch, a ligament beyond its failure force (or, on the law through failure, past its failure
deflection: a real modelled failure, the run going on with its damage), a level beyond the rotation limit or the
C0–C2 hinge beyond the moment of its tests — past it the model's laws describe nothing measured (the rising branch
ends where the fitted cubic turns; the laws were fitted on tests up to the onset of damage; the hinge's bilinear
curve is a straight line past its data, which would carry the head anywhere) and the chain no longer stands. The
discs' range is their law's rising branch (the paper states none), so ``off_branch`` ends it. Law deflections beyond
the tested range but on the rising branch are warned, not horizons (a ligament's fitted cubic still rises there, and
the shipped levels leave Appendix C's 0–0.05 in at rest already): the summary lists them, plainly, as extrapolated
before the horizon (:meth:`Validity.extrapolated`).
A strain rate beyond what the law as run stands for is warned, not a horizon (with the velocity term on, the factor
still rises past its calibration, and at the tests' high rate over-predicts their curves by up to 1.75×, MODEL.md
§18; with it off, the law is the quasi-static one, whose failure force the tests' means at 20–250 /s exceed by up
to 1.75×). Facet tension is warned and its first time stated (``facets_in_tension_from_s``), not a horizon: the
paper's contact is bilateral, separation is reported, not modelled (docs/MODEL.md), and on the shipped scenes it starts
15 and 7 ms before the horizon. With unilateral facets (``mjjoint impact --facet contact``) separation is modelled:
F8 ≥ 0, and a facet's opening is stated (``facets_open_from_s``), neither a warning nor a horizon
(:data:`INFO_KINDS`). A run that diverged (:func:`mjjoint.impact.run.divergence`) with no earlier horizon ends
its horizon at its stop time (``limited_by`` of kind ``diverged``). A run that leaves nothing is valid to its end.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from mjjoint import units as _units
from mjjoint.engine.level_states import LevelStates
from mjjoint.engine.scene import Scene, State
from mjjoint.impact.failure import FAILURE_GROUPS, failure_force, failure_tests
from mjjoint.law.constants import tested_range
from mjjoint.law.failure import RATE_CALIBRATED_UP_TO
from mjjoint.scene import params
from mjjoint_reference.quasistatic.history import RangeNote

__all__ = ["FACET_OPEN_GAP", "HORIZON_KINDS", "HORIZON_RULE", "INFO_KINDS", "LEVEL_ROTATION_LIMIT_DEG", "StrainRates",
           "Validity", "ValidityTracker", "horizon", "rows_before"]

LEVEL_ROTATION_LIMIT_DEG = 30.0
"""A level's rotation from home [deg] beyond which the chain is taken to have collapsed: this project's choice,
stated (no data set here gives the levels' rotation range; 30° is far beyond the few degrees at which the joints'
segment data end, docs/VALIDATION.md §4–§5). The engine's trigonometry is exact: the reference's small-angle limit
(5°, its ``trig = "small_angle"`` only) does not apply."""

HORIZON_KINDS = ("off_branch", "failure", "failed", "rotation", "extrapolated")
"""The kinds of warning whose first time ends the validity horizon."""

FACET_OPEN_GAP = 1e-6
"""Gap [m] beyond which a unilateral facet is reported open. Every gap > 0 carries F8 = 0, but a facet whose force
fades grazes its limit first: on the physiological neck in the NBDL pulse the soft contact lets go and takes hold
again at gaps of 1e-12 ... 1e-9 m (the constraint's own violation under load is up to 3e-9 m at 1e-5 s), at rows
that differ between time steps (the first gap > 0 at 67.5 ms at 1e-5 s, 72.0 ms at 5e-6 s); the first gap beyond
1 µm is at the same row at both steps on both shipped scenes (docs/VALIDATION.md §7)."""

INFO_KINDS = ("facet_open",)
"""The kinds of note that are information about the motion, not the model leaving its range."""

HORIZON_RULE = ("valid_until_s = the first recorded time at which a law deflection is beyond its law's rising "
                "branch, a ligament element's force beyond the mean failure force of its level's tests, a ligament "
                "on the law through failure past its failure deflection, a "
                f"level's rotation beyond {LEVEL_ROTATION_LIMIT_DEG:g} deg, or the C0-C2 moment beyond the moment of "
                "its tests, else the time a diverged run was stopped (limited_by kind 'diverged'), else the end of "
                "the run; the results are the rows before it")


def rows_before(t: np.ndarray, until: float | None) -> int:
    """How many of the increasing row times ``t`` [s] lie before the horizon ``until`` [s]: the results' rows (all
    where ``until`` is None; at least the first, the rest state)."""
    return int(t.size) if until is None else max(1, int(np.count_nonzero(t < until)))


def horizon(validity: dict) -> float | None:
    """The horizon [s] of a summary's ``validity`` entry (:meth:`Validity.as_json`); None where valid to the end."""
    return None if validity.get("valid_to_the_end", True) else validity["valid_until_s"]


@dataclass
class StrainRates:
    """The strain rates of a run's ligaments with a rate factor (``untested_rate``): per recorded row ``t`` [s] and
    element (``subjects``), ``rates`` [1/s] (rows × elements), the rate each one's law as run stands for
    (``limits``), and whether the scene's velocity term is on (else the laws are their quasi-static ones)."""

    subjects: tuple[str, ...]
    t: np.ndarray
    rates: np.ndarray
    limits: np.ndarray
    velocity_term: bool

    def peaks(self, until: float | None) -> dict[str, dict[str, float]]:
        """Each element's largest strain rate before ``until`` (None: the whole run) and its time."""
        rows = np.flatnonzero(self.t < until) if until is not None else np.arange(self.t.size)
        if rows.size == 0:
            return {}
        i = rows[np.argmax(self.rates[rows], axis=0)]
        return {s: {"peak_per_s": float(self.rates[i[k], k]), "time_s": float(self.t[i[k]]),
                    "limit_per_s": float(self.limits[k])} for k, s in enumerate(self.subjects)}


@dataclass
class Validity:
    """The range warnings of a run (first time each, as :class:`RangeNote`) and its validity horizon [s]
    (None: valid to its end)."""

    notes: list[RangeNote]
    valid_until: float | None
    facet_mode: str = "equality"
    """The run's facet mode (:data:`mjjoint.scene.facets.FACET_MODES`)."""
    strain_rates: StrainRates | None = None
    """The strain rates of its ligaments with a rate factor (None: the scene has none)."""
    diverged: tuple[float, str] | None = None
    """Where the run left physics and was stopped: its stop time [s] and why (:func:`mjjoint.impact.run.divergence`).
    With no earlier horizon it ends the horizon there (:meth:`stop`)."""

    def add(self, note: RangeNote) -> None:
        """One more warning of the run (the C0–C2 hinge's, judged by the run from its columns), in time order; a
        :data:`HORIZON_KINDS` one ends the horizon at its first time if nothing did before."""
        self.notes = sorted([*self.notes, note], key=lambda n: n.time)
        if note.kind in HORIZON_KINDS and (self.valid_until is None or note.time < self.valid_until):
            self.valid_until = note.time

    def extrapolated(self) -> list[RangeNote]:
        """The law deflections beyond their tested range (kind ``untested``) before the horizon: the elements whose
        forces are extrapolated within the results."""
        return [n for n in self.notes if n.kind == "untested"
                and (self.valid_until is None or n.time < self.valid_until)]

    def stop(self, time: float, reason: str) -> None:
        """The run diverged at ``time`` (``reason``): the horizon ends there unless a range warning ended it
        before (the rows leading into a blow-up are no results to the end)."""
        self.diverged = (time, reason)
        if self.valid_until is None or time < self.valid_until:
            self.valid_until = time

    def _limited_by_divergence(self) -> bool:
        return self.diverged is not None and self.limited_by() is None

    def limited_by(self) -> RangeNote | None:
        """The warning that ends the horizon (None if none does)."""
        ends = [n for n in self.notes if n.kind in HORIZON_KINDS]
        return min(ends, key=lambda n: n.time) if ends else None

    def summary_line(self, also: list[RangeNote] = ()) -> str:
        """One line for all the notes and ``also`` (the run's other warnings: the static start, the C0–C2 hinge):
        how many of each kind, the first time, the horizon, where the details are (the facets' opening,
        :data:`INFO_KINDS`, counted apart: it is no range warning); the counts add up to the run's warnings."""
        ranges = [n for n in [*also, *self.notes] if n.kind not in INFO_KINDS]
        kinds: dict[str, int] = {}
        for n in ranges:
            kinds[n.kind] = kinds.get(n.kind, 0) + 1
        first = self.limited_by()
        until = "valid to its end" if first is None else \
            f"valid until t = {first.time:.6g} s ({first.subject}: {first.kind}, {first.value:.4g} against " \
            f"{first.limit:.4g} {first.unit})"
        if self._limited_by_divergence():
            until = f"valid until t = {self.diverged[0]:.6g} s (the run diverged there: {self.diverged[1]})"
        counts = ", ".join(f"{k} {v}" for k, v in kinds.items())
        left = (f"the impact run leaves the model's range in {len(ranges)} ways ({counts}), first at "
                f"t = {min(n.time for n in ranges):.6g} s" if ranges else "the impact run stays in the model's range")
        opened = [n for n in self.notes if n.kind == "facet_open"]
        facets = (f"; facets open (unilateral, information) at {len(opened)} levels, first at "
                  f"t = {min(n.time for n in opened):.6g} s" if opened else "")
        return (f"{left}{facets}; {until}; details: --verbose or the JSON summary's {len(ranges) + len(opened)} "
                f"warnings")

    def as_json(self, simulated: float) -> dict:
        """``{"valid_until_s", "valid_to_the_end", "rule", "limited_by", "extrapolated_before_horizon",
        "rotation_limit_deg", "facet_mode", "facets_in_tension_from_s", "facets_open_from_s", "facets_note"}``."""
        first = self.limited_by()
        limited = None if first is None else first.as_dict()
        if self._limited_by_divergence():
            limited = {"text": f"the run diverged at t = {self.diverged[0]:.6g} s: {self.diverged[1]}",
                       "kind": "diverged", "subject": "run", "time": self.diverged[0], "reason": self.diverged[1]}
        apart = [n.time for n in self.notes if n.kind == "facet_tension"]
        opened = [n.time for n in self.notes if n.kind == "facet_open"]
        extrapolated = self.extrapolated()
        return {"valid_until_s": simulated if self.valid_until is None else self.valid_until,
                "valid_to_the_end": self.valid_until is None, "rule": HORIZON_RULE,
                "limited_by": limited,
                "extrapolated_before_horizon": {
                    "what": "law deflections beyond the range their constants were tested on, before the horizon: "
                            "these elements' forces are the fitted laws extrapolated (on their rising branches)",
                    "count": len(extrapolated),
                    "first": None if not extrapolated else {"subject": extrapolated[0].subject,
                                                            "time_s": extrapolated[0].time},
                    "subjects": [n.subject for n in extrapolated]},
                "rotation_limit_deg": LEVEL_ROTATION_LIMIT_DEG,
                "facet_mode": self.facet_mode,
                "facets_in_tension_from_s": min(apart) if apart else None,
                "facets_open_from_s": min(opened) if opened else None,
                "facets_note": _FACETS_NOTE[self.facet_mode],
                **({} if self.strain_rates is None else {"ligament_strain_rates": {
                    "what": "the largest strain rate (tendon speed / L0) before the horizon of each ligament on the "
                            "law through failure with a rate factor, and the rate its law as run stands for: "
                            + ("the velocity term is on: the rate factor's calibration, Mattucci et al. 2012's medium "
                               "rate" if self.strain_rates.velocity_term else "the velocity term is off: the "
                               "quasi-static law (MODEL.md §18)"),
                    "velocity_term": self.strain_rates.velocity_term,
                    "peaks_before_horizon": self.strain_rates.peaks(self.valid_until)}})}


_FACETS_NOTE = {
    "equality": "the paper's facet contact is bilateral: where F8 < 0 the facets would separate, which is reported, "
                "not modelled (docs/MODEL.md); it does not end the horizon (mjjoint impact --facet contact: "
                "unilateral facets)",
    "contact": "unilateral facets (--facet contact): a facet opens (F8 = 0) instead of pulling, and closes again; "
               f"its opening (a gap beyond {FACET_OPEN_GAP:g} m) is information (kind facet_open), neither a range "
               "warning nor a horizon"}


_DEFLECTION_KINDS = ("off_branch", "untested", "failed")
"""The kinds judged on the law deflections, in the order a channel's crossings are noted."""


@dataclass
class _LevelLimits:
    """One level's judged quantities: its deflection channels' names and, per kind of :data:`_DEFLECTION_KINDS`,
    their limits ``lo``, ``hi`` (kinds × channels; ±inf where a kind does not apply), the element names, their
    failure forces and the level's home γ."""

    subjects: list[str]
    lo: np.ndarray
    hi: np.ndarray
    elements: list[str]
    failure: np.ndarray
    gamma0: float


class ValidityTracker:
    """Judges every recorded row of an impact run of ``scene`` (a head–neck chain) and keeps, per kind, channel and
    end of its range, the first crossing and how many rows crossed."""

    def __init__(self, scene: Scene):
        tests = failure_tests()
        default = tested_range("PLL", _units.SI)  # the reference's default for a ligament without a tested_range
        self.level_names = tuple(scene.chain.level_names)
        self._levels = []
        for name, level in zip(self.level_names, scene.levels, strict=True):
            laws, joint = level.laws, level.joint
            parts = ("x", "y") if level.component else ("",)
            subjects: list[str] = []
            lo = np.full((len(_DEFLECTION_KINDS), len(joint.elements) * len(parts)), -math.inf)
            hi = np.full_like(lo, math.inf)
            eq = 0  # the Eq 2.1 channels' rank in the level's law set (a law through failure is not in it)
            for k, (i, part) in enumerate((i, p) for i in range(len(joint.elements)) for p in parts):
                e = joint.elements[i]
                if level.axial[i] and level.component:  # an axial element among component ones: its first only
                    if part == "y":
                        subjects.append(f"{name}.{e.name}.unused")
                        continue
                    part = ""
                if e.law is not None:  # axial: its own failure, no rising branch to leave, fitted to failure
                    hi[2, k] = e.law.failure_deflection
                else:
                    rng = e.tested_range or ((default.x_lo, default.x_hi) if e.kind == "tension" else None)
                    lo[0, k], hi[0, k] = (laws.lo[eq] if not laws.slack else -math.inf), laws.hi[eq]  # off_branch
                    if rng is not None:
                        lo[1, k], hi[1, k] = rng  # untested, slack or not: MODEL.md §5's tested range (below 0 too)
                    eq += 1
                subjects.append(f"{name}.{e.name}{'.' + part if part else ''}")
            names = [e.name for e in joint.elements]
            failure = [failure_force(e.name, name, tests, names).force_N if e.name in FAILURE_GROUPS and e.law is None
                       else math.inf for e in joint.elements]
            self._levels.append(_LevelLimits(subjects, lo, hi, [e.name for e in joint.elements], np.array(failure),
                                             level.joint.gamma))
        self._lo = np.concatenate([lim.lo for lim in self._levels], axis=1)
        self._hi = np.concatenate([lim.hi for lim in self._levels], axis=1)
        self._failure = np.concatenate([lim.failure for lim in self._levels])
        self._gamma0 = np.array([lim.gamma0 for lim in self._levels])
        self._channels = np.cumsum([0] + [lim.lo.shape[1] for lim in self._levels])
        """All levels' limits side by side (the levels' deflection channels and elements bottom-up), and where each
        level's channels begin."""
        self._scene = scene
        rated = [(f"{name}.{e.name}", t,
                  RATE_CALIBRATED_UP_TO if level.joint.velocity_enabled else e.law.reference_rate)
                 for name, level in zip(self.level_names, scene.levels, strict=True)
                 for e, t in zip(level.joint.elements, level.tendons, strict=True)
                 if e.law is not None and e.law.rate_sensitivity > 0.0]
        self._rated = [subject for subject, _, _ in rated]
        self._rated_tendons = np.array([t for _, t, _ in rated], dtype=int)
        self._rated_limit = np.array([limit for _, _, limit in rated])
        self._rated_l0 = scene.model.tendon_user[self._rated_tendons, params.U["L0"]]
        """The elements whose law has a rate factor (:attr:`_rated`), their tendons, the strain rate their law as run
        stands for (``untested_rate``) and their rest lengths L0."""
        self._rate_off = not all(level.joint.velocity_enabled for level in scene.levels)
        self._rate_rows: list[tuple[float, np.ndarray]] = []
        """The strain rates of the elements of :attr:`_rated` at every row (for the peaks before the horizon)."""
        self._first: dict[tuple[str, str, float], tuple[float, float, float, str]] = {}
        self._count: dict[tuple[str, str, float], int] = {}
        self._counts = {"below": np.zeros(self._lo.shape, dtype=int), "above": np.zeros(self._lo.shape, dtype=int),
                        "failure": np.zeros(self._failure.shape, dtype=int),
                        "rotation": np.zeros((len(self._levels), 2), dtype=int),
                        "facet_tension": np.zeros(len(self._levels), dtype=int)}
        """How many rows crossed, per kind, channel and end of every judged quantity (the kinds of
        :data:`_DEFLECTION_KINDS` below and above their ranges; failure per element; rotation per level, below and
        above; facet tension per level): counted for all levels at once."""
        self._where: dict[tuple[str, str, float], tuple[str, tuple[int, ...]]] = {}
        """Where in :attr:`_counts` each crossing's count lies (by its :attr:`_first` key)."""
        self.rows = 0

    def _hit(self, kind: str, subject: str, t: float, value: float, limit: float, unit: str) -> None:
        key = (kind, subject, limit)  # each end of a range apart, as the reference's range checks
        self._count[key] = self._count.get(key, 0) + 1
        self._first.setdefault(key, (t, value, limit, unit))

    def _first_hit(self, where: tuple[str, tuple[int, ...]], kind: str, subject: str, t: float, value: float,
                   limit: float, unit: str) -> None:
        key = (kind, subject, limit)  # each end of a range apart, as the reference's range checks
        self._first.setdefault(key, (t, value, limit, unit))
        self._where[key] = where

    def observe(self, t: float, states: LevelStates | Sequence[State]) -> None:
        """Judge the row at time ``t`` from the levels' states (bottom-up: :meth:`Scene.level_states`, or
        :meth:`Scene.states`' list). Every level is judged and counted at once; a crossing seen for the first time is
        then noted level by level, in the order of its level's channels and kinds."""
        s = states if isinstance(states, LevelStates) else LevelStates.of(states)
        self.rows += 1
        x = s.deflection.ravel()
        force = np.hypot(s.forces[:, 0], s.forces[:, 1])
        rotation = np.degrees(s.gamma - self._gamma0)
        crossed = {"below": x < self._lo, "above": x > self._hi, "failure": force > self._failure,
                   "rotation": np.column_stack([rotation < -LEVEL_ROTATION_LIMIT_DEG,
                                                rotation > LEVEL_ROTATION_LIMIT_DEG]),
                   "facet_tension": s.F8 < 0.0}
        new = {k: c & (self._counts[k] == 0) for k, c in crossed.items()}
        for k, c in crossed.items():
            self._counts[k] += c
        if any(n.any() for n in new.values()):  # rare: the first crossings, noted in the per-level order
            self._note_first(t, s, x, force, rotation, new)
        if self._rated:
            rates = self._scene.data.ten_velocity[self._rated_tendons] / self._rated_l0
            self._rate_rows.append((t, rates))
            for i in np.flatnonzero(rates > self._rated_limit):
                self._hit("untested_rate", self._rated[i], t, float(rates[i]), float(self._rated_limit[i]), "1/s")
        if self._scene.facet == "contact":
            for name, level in zip(self.level_names, self._scene.levels, strict=True):
                gap = level.facet_gap(self._scene.data)
                if gap > FACET_OPEN_GAP:
                    self._hit("facet_open", f"{name}.facet", t, gap, FACET_OPEN_GAP, "m")

    def _note_first(self, t: float, s: LevelStates, x: np.ndarray, force: np.ndarray, rotation: np.ndarray,
                    new: dict[str, np.ndarray]) -> None:
        for k, (name, lim) in enumerate(zip(self.level_names, self._levels, strict=True)):
            c0, c1, e0 = int(self._channels[k]), int(self._channels[k + 1]), s.bounds[k]
            for i in range(c0, c1):
                for j, kind in enumerate(_DEFLECTION_KINDS):
                    for end, limits in (("below", self._lo), ("above", self._hi)):
                        if new[end][j, i]:
                            self._first_hit((end, (j, i)), kind, lim.subjects[i - c0], t, float(x[i]),
                                            float(limits[j, i]), "m")
            for i in np.flatnonzero(new["failure"][e0:s.bounds[k + 1]]):
                self._first_hit(("failure", (e0 + i,)), "failure", f"{name}.{lim.elements[i]}", t,
                                float(force[e0 + i]), float(lim.failure[i]), "N")
            for end in np.flatnonzero(new["rotation"][k]):
                rot = float(rotation[k])
                self._first_hit(("rotation", (k, end)), "rotation", f"{name}.rotation", t, rot,
                                math.copysign(LEVEL_ROTATION_LIMIT_DEG, rot), "deg")
            if new["facet_tension"][k]:
                self._first_hit(("facet_tension", (k,)), "facet_tension", f"{name}.F8", t, float(s.F8[k]), 0.0, "N")

    def validity(self) -> Validity:
        """The notes, earliest first, and the horizon."""
        texts = {"untested": "deflection {v:.6g} {u} is outside the tested range of its constants (limit {lim:.6g} "
                             "{u})",
                 "off_branch": "deflection {v:.6g} {u} is beyond the rising branch of its law (limit {lim:.6g} {u}, "
                               "MODEL.md §5c)",
                 "failure": "force {v:.6g} {u} is beyond the mean failure force of its level's tests ({lim:.6g} {u}, "
                            "mjjoint/data/neck/ligament_failure.csv)",
                 "failed": "deflection {v:.6g} {u} is past its law's failure deflection ({lim:.6g} {u}, MODEL.md §18): "
                           "the ligament failed",
                 "rotation": "rotation {v:.4g} {u} from home is beyond the {lim:g} {u} limit (chain collapse)",
                 "facet_tension": "facet force {v:.6g} {u} < 0: the facets would separate",
                 "untested_rate": ("strain rate {v:.4g} {u} is beyond the quasi-static law's {lim:g} {u} (the "
                                   "scene's velocity term is off: no rate factor; MODEL.md §18)" if self._rate_off else
                                   "strain rate {v:.4g} {u} is beyond its rate factor's calibration (up to {lim:g} "
                                   "{u}, Mattucci et al. 2012's medium rate; extrapolated, MODEL.md §18)"),
                 "facet_open": "the unilateral facet is open, gap {v:.3g} {u} > {lim:.3g} {u} (F8 = 0; "
                               "information, not a range warning)"}
        notes = []
        for (kind, subject, _), (t, v, lim, u) in sorted(self._first.items(), key=lambda item: item[1][0]):
            where = self._where.get((kind, subject, lim))
            n = self._count[(kind, subject, lim)] if where is None else int(self._counts[where[0]][where[1]])
            text = f"{subject}: t = {t:.6g} s: {texts[kind].format(v=v, u=u, lim=lim)} (at {n} of {self.rows} rows)"
            notes.append(RangeNote(text, kind=kind, subject=subject, time=t, value=v, limit=lim, unit=u, count=n,
                                   steps=self.rows))
        ends = [n.time for n in notes if n.kind in HORIZON_KINDS]
        rates = None if not self._rate_rows else StrainRates(
            tuple(self._rated), np.array([t for t, _ in self._rate_rows]),
            np.array([r for _, r in self._rate_rows]), self._rated_limit.copy(), not self._rate_off)
        return Validity(notes, min(ends) if ends else None, self._scene.facet, strain_rates=rates)
