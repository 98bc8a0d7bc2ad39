"""The neck muscles of a muscled head–neck description, for the dynamic reference (docs/CHAIN.md §10).

Written from the description's ``muscles`` object and MuJoCo's documented muscle (:mod:`..law.muscle`), not from
the engine's code: the reference computes each muscle's path itself, from the bodies' poses of its own equations.

**Paths.** A path point is given in the MuJoCo frame of its body: ``pos_m = (X, Z)`` (X anterior, Z superior), the
paper's ``p = (−X, Z)``. Each body's frame, in T1's axes (the reference's inertial frame), is:

* T1: T1's own axes (T1 is the frame);
* a vertebra k of the chain: origin O3_k, angle θ_k − (α_k + γ0_k) (its C7 frame turned back by its level's
  α + γ0: the frame its level's C7-side points are given in at home);
* C1 (two-joint upper neck): origin the top vertebra's load point (the C1–C2 hinge), angle θ_top + ψ₁ − (α + γ0)_top;
* the head: origin its hinge (the lumped one, or C0–C1 on C1), angle θ_top + Σψ − (α + γ0)_top.

A point at ``p`` in a frame (o, a) moving at (ȯ, ȧ) is at ``x = o + R(a) p`` with velocity ``ȯ + ȧ S R(a) p``. The
muscle's length is the sum of its segments' lengths, its velocity the sum of each segment's unit vector times the
difference of its ends' velocities; a muscle of tension T (``−`` MuJoCo's actuator force) pulls each point towards
its neighbours: ``T (u_j − u_{j−1})`` at point j (``u_j`` the unit vector from point j to j + 1, none beyond the
ends).

**Controls.** As the engine's impact run (its module ``muscle_control``, written again here from docs/CHAIN.md §10):
the start at every muscle's baseline activation (its own ``baseline``, else the set's), the upper neck's hinges
without preload, reached by continuation: every muscle at the co-contraction level (the set's ``baseline``) in steps
of at most :data:`START_STEP` with the whole preloads, then on to the baselines while the preloads go; over each
output interval from row ``t_k`` the control ``clip(baseline + gain · max(0, L̃(s) − L̃(0) − threshold), 0, 1)``, ``s``
the latest
row at or before ``t_k − delay``, held over the interval; activations by :meth:`..law.muscle.Muscle.activation_rate`.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from ..errors import InputError
from ..law.muscle import Muscle, MuscleBank, MuscleShape

__all__ = ["DELAY_TOLERANCE_S", "HANDOVER_STEP", "START_STEP", "DelayLine", "MusclePoints", "MuscleSet", "PathMuscle",
           "PathPulls", "parse_muscles"]

START_STEP = 0.05
"""The largest step in activation between two static starts of the continuation."""
HANDOVER_STEP = 0.01
"""The largest step in any activation while the muscles take the head over from the preloads."""
DELAY_TOLERANCE_S = 1e-9
"""A recorded row counts as at ``t − delay`` within this [s]."""

_S = np.array([[0.0, -1.0], [1.0, 0.0]])


def _number(v) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


@dataclass(frozen=True)
class PathMuscle:
    """One muscle: MuJoCo's muscle law and its path points (body, ``p`` in the paper's sense of the body's MuJoCo
    frame [m])."""

    law: Muscle
    bodies: tuple[str, ...]
    points: np.ndarray


@dataclass(frozen=True)
class MusclePoints:
    """Every muscle's path points in one list (:meth:`MuscleSet.geometry` evaluates them at once): ``bodies`` the
    bodies met, per point its body's index there (``body``), its muscle (``point_muscle``) and its position
    ``local`` in its body's frame [m]; per segment (two successive points of one muscle) its ``tail`` and ``head``
    points and its muscle."""

    bodies: tuple[str, ...]
    body: np.ndarray
    point_muscle: np.ndarray
    local: np.ndarray
    tail: np.ndarray
    head: np.ndarray
    segment_muscle: np.ndarray

    @classmethod
    def of(cls, muscles: tuple[PathMuscle, ...]) -> MusclePoints:
        names = tuple(b for b in dict.fromkeys(b for m in muscles for b in m.bodies))
        where = {b: i for i, b in enumerate(names)}
        point_bodies = tuple(b for m in muscles for b in m.bodies)
        owner = np.concatenate([np.full(len(m.bodies), k) for k, m in enumerate(muscles)])
        start = np.cumsum([0] + [len(m.bodies) for m in muscles])
        tail = np.concatenate([np.arange(start[k], start[k + 1] - 1) for k in range(len(muscles))])
        return cls(names, np.array([where[b] for b in point_bodies]), owner,
                   np.vstack([np.asarray(m.points, dtype=float) for m in muscles]), tail, tail + 1, owner[tail])


@dataclass(frozen=True)
class PathPulls:
    """The path points at a state (:meth:`MuscleSet.geometry`), in the order of :attr:`MuscleSet.points`: per point
    its muscle, its position ``x`` and the sum ``pull`` of its segments' unit vectors (chain units); a muscle of
    tension ``T`` pulls point ``j`` with ``T · pull[j]``."""

    muscle: np.ndarray
    x: np.ndarray
    pull: np.ndarray


@dataclass(frozen=True)
class MuscleSet:
    """The description's muscles, each one's baseline activation and the stretch reflex (delay [s], gain)."""

    muscles: tuple[PathMuscle, ...]
    baseline: np.ndarray
    delay: float
    gain: float
    level: float
    threshold: float
    """The co-contraction level (``activation.baseline``) the start's continuation passes through."""

    @cached_property
    def bank(self) -> MuscleBank:
        """The muscles' laws, evaluated together (:class:`~mjjoint_reference.law.muscle.MuscleBank`)."""
        return MuscleBank([m.law for m in self.muscles])

    def start_path(self) -> list[tuple[np.ndarray, float]]:
        """The static start's continuation (module docstring): the activations and the share of the hinges'
        preloads at each step, every step changing no activation by more than :data:`START_STEP`."""
        n1 = max(1, math.ceil(self.level / START_STEP - 1e-9))
        path = [(np.full(self.baseline.size, self.level * (k + 1) / n1), 1.0) for k in range(n1)]
        n2 = max(1, math.ceil(float(np.max(np.abs(self.baseline - self.level))) / HANDOVER_STEP - 1e-9))
        path += [(self.level + (self.baseline - self.level) * (k + 1) / n2, 1.0 - (k + 1) / n2)
                 for k in range(n2 - 1)]
        return [*path, (self.baseline.copy(), 0.0)]

    @cached_property
    def points(self) -> MusclePoints:
        """Every muscle's path points in one list (:class:`MusclePoints`)."""
        return MusclePoints.of(self.muscles)

    def geometry(self, frames: dict[str, tuple[np.ndarray, float, np.ndarray, float]], length_unit: float
                 ) -> tuple[np.ndarray, np.ndarray, PathPulls]:
        """Every muscle's length and velocity [m, m/s] and every path point's position and unit pull direction
        sum ``u_j − u_{j−1}`` (``u`` the unit vectors of its muscle's segments, 0 beyond the ends) in the chain's
        units, from the bodies' ``frames`` (origin, angle, origin velocity, rate; chain units, T1's axes)."""
        pts = self.points
        origin = np.array([frames[b][0] for b in pts.bodies], dtype=float)
        angle = np.array([frames[b][1] for b in pts.bodies], dtype=float)
        origin_rate = np.array([frames[b][2] for b in pts.bodies], dtype=float)
        rate = np.array([frames[b][3] for b in pts.bodies], dtype=float)
        c, s_ = np.cos(angle[pts.body]), np.sin(angle[pts.body])
        p = pts.local
        rp = np.column_stack([c * p[:, 0] - s_ * p[:, 1], s_ * p[:, 0] + c * p[:, 1]]) / length_unit
        x = origin[pts.body] + rp
        v = origin_rate[pts.body] + rate[pts.body, None] * (rp @ _S.T)
        seg = x[pts.head] - x[pts.tail]
        norms = np.hypot(seg[:, 0], seg[:, 1])
        units = seg / norms[:, None]
        n = len(self.muscles)
        lengths = np.bincount(pts.segment_muscle, weights=norms, minlength=n) * length_unit
        speeds = np.bincount(pts.segment_muscle, weights=np.sum(units * (v[pts.head] - v[pts.tail]), axis=1),
                             minlength=n) * length_unit
        pull = np.zeros_like(x)
        pull[pts.tail] += units
        pull[pts.head] -= units
        return lengths, speeds, PathPulls(pts.point_muscle, x, pull)

    def scaled_lengths(self, lengths: np.ndarray) -> np.ndarray:
        """``(length − L_T)/L_0`` per muscle."""
        return np.array([m.law.scaled_length(v) for m, v in zip(self.muscles, lengths, strict=True)])


@dataclass
class DelayLine:
    """The recorded scaled lengths and the controls they give (module docstring)."""

    muscles: MuscleSet
    times: list[float] = field(default_factory=list)
    stretch: list[np.ndarray] = field(default_factory=list)

    def record(self, t: float, scaled: np.ndarray) -> np.ndarray:
        """Record row ``t``'s scaled lengths; return the controls of the interval from ``t``."""
        self.times.append(t)
        self.stretch.append(np.asarray(scaled, dtype=float))
        mus = self.muscles
        i = max(0, bisect.bisect_right(self.times, t - mus.delay + DELAY_TOLERANCE_S) - 1)
        stretch = np.maximum(0.0, self.stretch[i] - self.stretch[0] - mus.threshold)
        return np.clip(mus.baseline + mus.gain * stretch, 0.0, 1.0)


def _require(obj, key: str, where: str, ok, allowed: str):
    value = obj.get(key) if isinstance(obj, dict) else None
    if not ok(value):
        raise InputError(f"{where}.{key}", allowed, value)
    return value


def parse_muscles(obj, bodies: tuple[str, ...]) -> MuscleSet:
    """Validate the ``muscles`` object (docs/CHAIN.md §10) against the bodies ``bodies`` of the chain.

    Raises
    ------
    InputError
        Naming ``muscles.set[<name>].<field>`` or ``muscles.activation.<field>``.
    """
    if not isinstance(obj, dict):
        raise InputError("muscles", "an object with shape, time_constants_s, activation, set", obj)
    shape_obj = obj.get("shape", {})
    default = MuscleShape()
    shape = MuscleShape(**{k: float(shape_obj.get(k, getattr(default, k)))
                           for k in ("lmin", "lmax", "vmax", "fpmax", "fvmax")})
    taus = obj.get("time_constants_s", [0.01, 0.04])
    activation = obj.get("activation")
    if not isinstance(activation, dict):
        raise InputError("muscles.activation", "an object with baseline and reflex", activation)
    baseline = _require(activation, "baseline", "muscles.activation", lambda v: _number(v) and 0.0 <= v <= 1.0,
                        "an activation in [0, 1]")
    reflex = activation.get("reflex", {"delay_s": 0.0, "stretch_gain": 0.0})
    delay = _require(reflex, "delay_s", "muscles.activation.reflex", lambda v: _number(v) and v >= 0.0,
                     "a delay >= 0 [s]")
    gain = _require(reflex, "stretch_gain", "muscles.activation.reflex", lambda v: _number(v) and v >= 0.0,
                    "a gain >= 0")
    threshold = reflex.get("threshold", 0.0)
    if not (_number(threshold) and threshold >= 0.0):
        raise InputError("muscles.activation.reflex.threshold", "a stretch >= 0 [L0]", threshold)
    entries = obj.get("set")
    if not (isinstance(entries, list) and entries):
        raise InputError("muscles.set", "a list of at least one muscle", entries)
    out, baselines = [], []
    for k, entry in enumerate(entries):
        name = entry.get("name") if isinstance(entry, dict) else None
        where = f"muscles.set[{name if isinstance(name, str) else k}]"
        values = {key: _require(entry, key, where, lambda v: _number(v) and v > 0.0, f"a positive {what}")
                  for key, what in (("peak_force_N", "force [N]"), ("optimal_length_m", "length [m]"),
                                    ("tendon_length_m", "length [m]"))}
        own = entry.get("baseline", baseline)
        if not (_number(own) and 0.0 <= own <= 1.0):
            raise InputError(f"{where}.baseline", "an activation in [0, 1]", own)
        baselines.append(float(own))
        path = entry.get("path")
        if not (isinstance(path, list) and len(path) >= 2):
            raise InputError(f"{where}.path", "at least two path points", path)
        names, points = [], []
        for i, point in enumerate(path):
            body = point.get("body") if isinstance(point, dict) else None
            if body not in bodies:
                raise InputError(f"{where}.path[{i}].body", f"one of {bodies}", body)
            pos = point.get("pos_m")
            if not (isinstance(pos, list) and len(pos) == 2 and all(_number(v) for v in pos)):
                raise InputError(f"{where}.path[{i}].pos_m", "two numbers (X, Z) [m]", pos)
            names.append(body)
            points.append((-float(pos[0]), float(pos[1])))
        optimal, tendon = values["optimal_length_m"], values["tendon_length_m"]
        law = Muscle(name=str(name), peak_force_N=float(values["peak_force_N"]),
                     length_range_m=(tendon + shape.lmin * optimal, tendon + shape.lmax * optimal),
                     operating_range=(shape.lmin, shape.lmax), shape=shape,
                     time_constants_s=(float(taus[0]), float(taus[1])))
        out.append(PathMuscle(law, tuple(names), np.array(points)))
    return MuscleSet(tuple(out), np.array(baselines), float(delay), float(gain), float(baseline), float(threshold))
