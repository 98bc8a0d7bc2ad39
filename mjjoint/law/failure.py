"""The ligament law through failure (MODEL.md §18): toe, linear, traumatic, post-failure; damage kept.

The engine side's Python copy; the reference's (``mjjoint_reference.law.ligament_law``) is written apart from it and
the two are compared in tests/law/test_failure.py. SI throughout: deflection ``x`` [m] (elongation from the
zero-force length), force [N]. The state of one ligament is ``x_max`` [m], the largest deflection it has reached
in the run; the force is ``P(x, x_max) = g(x_max) E(x)``:

=================  ===========================  ============================================================
region             deflection                   ``E(x)``
=================  ===========================  ============================================================
slack              ``x ≤ 0``                    0
toe                ``0 < x ≤ x_t``              ``k₀ x + (k − k₀) x² / (2 x_t)``
linear             ``x_t < x ≤ x_y``            ``k (x − x_t/2) + k₀ x_t/2``  (= ``F_y`` at ``x_y``)
traumatic          ``x_y < x ≤ x_f``            ``F_y + k u + c₂ u² + c₃ u³``, ``u = x − x_y``
post-failure       ``x > x_f``                  ``F_f``, times ``g(x_max) = exp(−((x_max − x_f)/λ)²)``
=================  ===========================  ============================================================

with ``d = x_f − x_y``, ``ΔF = F_f − F_y``, ``c₂ = (3ΔF − 2kd)/d²``, ``c₃ = (kd − 2ΔF)/d³`` (the cubic leaving
yield with slope ``k`` and reaching the peak ``(x_f, F_f)`` with slope 0); ``g = 1`` while ``x_max ≤ x_f``.
``k₀`` (``0 ≤ k₀ ≤ k``, default 0) is the toe's slope at zero deflection. C1 on ``x > 0`` for ``x_t > 0``.
With a rate sensitivity ``β`` the force is multiplied by ``s(ε̇) = 1 + β ln(max(ε̇, ε̇_qs)/ε̇_qs)`` of the strain
rate ``ε̇`` [1/s] (the caller's ``v / L0``); ``β = 0`` (the default) is the quasi-static law. A failed ligament
(``x_max > x_f``) carries at most ``g(x_max) F_f`` for the rest of the run.

Examples
--------
>>> law = FailureLaw.from_fields({"toe_end_m": 0.001, "stiffness_N_per_m": 1.0e5, "yield_m": 0.003,
...                               "yield_force_N": 250.0, "failure_m": 0.004, "failure_force_N": 300.0,
...                               "decay_m": 0.0005})
>>> round(float(law.force(0.002, 0.0)), 9), round(float(law.force(0.002, 0.006)), 3)
(150.0, 0.0)
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import brentq

from mjjoint.errors import InputError

__all__ = ["FIELDS", "LAWS_FILE", "OPTIONAL_FIELDS", "RATE_CALIBRATED_UP_TO", "RATE_FIELDS", "FailureLaw",
           "load_failure_law"]

FloatArray = NDArray[np.float64]

LAWS_FILE = "validation/mattucci_ligaments/failure_laws.json"
"""The shipped laws through failure, fitted per ligament and level (``mjjoint.data``; written by
``python -m mjjoint.validation.failure_laws``)."""
FIELDS = ("toe_end_m", "stiffness_N_per_m", "yield_m", "yield_force_N", "failure_m", "failure_force_N", "decay_m")
"""A law's fields (JSON keys), SI: m, N/m, N."""
RATE_FIELDS = ("rate_sensitivity", "reference_strain_rate_per_s")
"""Optional fields of the rate factor: ``β`` (≥ 0, default 0) and ``ε̇_qs`` [1/s] (> 0, default 0.5)."""
OPTIONAL_FIELDS = {"rate_sensitivity": 0.0, "reference_strain_rate_per_s": 0.5, "toe_stiffness_N_per_m": 0.0}
"""Every optional field and its default: :data:`RATE_FIELDS`, and ``k₀`` [N/m] (0 ≤ ``k₀`` ≤ ``k``)."""
RATE_CALIBRATED_UP_TO = 20.0
"""[1/s] The highest strain rate the shipped laws' rate factors are calibrated on: Mattucci et al. (2012)'s medium
rate (:mod:`mjjoint.validation.failure_rates`; tested equal). Above it the factor is extrapolated, and at 150–250 /s
it over-predicts the specimens' curves (MODEL.md §18)."""
_JOIN_RTOL = 1e-9


@dataclass(frozen=True)
class FailureLaw:
    """One ligament's law through failure, checked on construction.

    Parameters
    ----------
    toe_end : float
        ``x_t`` [m] ≥ 0.
    stiffness : float
        ``k`` [N/m] > 0.
    yield_deflection, yield_force : float
        ``x_y`` [m] > ``x_t``; ``F_y`` [N], which must equal ``k (x_y − x_t/2) + k₀ x_t/2`` (the regions join).
    failure_deflection, failure_force : float
        ``x_f`` [m] > ``x_y`` (no failure before yield); ``F_f`` [N] ≥ ``F_y + k (x_f − x_y)/3`` (the traumatic cubic
        rises monotonically to its peak).
    decay : float
        ``λ`` [m] > 0.
    rate_sensitivity, reference_rate : float
        ``β`` ≥ 0 and ``ε̇_qs`` [1/s] > 0 of the rate factor.
    toe_stiffness : float
        ``k₀`` [N/m], the toe's slope at zero deflection: ``0 ≤ k₀ ≤ k``.
    name, source : str
        Field prefix and file named in errors.

    Raises
    ------
    InputError
        Naming the file and the field: a non-finite value, a negative stiffness, a toe slope outside [0, k], a
        failure before yield, regions that do not join.
    """

    toe_end: float
    stiffness: float
    yield_deflection: float
    yield_force: float
    failure_deflection: float
    failure_force: float
    decay: float
    rate_sensitivity: float = 0.0
    reference_rate: float = 0.5
    toe_stiffness: float = 0.0
    name: str = ""
    source: str | None = None

    def __post_init__(self) -> None:
        values = self.parameters()
        for key, value in zip(FIELDS, values, strict=True):
            if not math.isfinite(value):
                self._refuse(key, "a finite number", value)
        x_t, k, x_y, f_y, x_f, f_f, lam = values
        if not k > 0.0:
            self._refuse("stiffness_N_per_m", "a stiffness > 0 N/m", k)
        if x_t < 0.0:
            self._refuse("toe_end_m", "a toe end >= 0 m", x_t)
        if not x_y > x_t:
            self._refuse("yield_m", f"a yield deflection > the toe end {x_t:.6g} m", x_y)
        if not x_f > x_y:
            self._refuse("failure_m", f"a failure deflection > the yield deflection {x_y:.6g} m (a failure before "
                         "yield is refused)", x_f)
        if not lam > 0.0:
            self._refuse("decay_m", "a decay length > 0 m", lam)
        beta, rate0 = float(self.rate_sensitivity), float(self.reference_rate)
        if not (math.isfinite(beta) and beta >= 0.0):
            self._refuse("rate_sensitivity", "a finite rate sensitivity >= 0", beta)
        if not (math.isfinite(rate0) and rate0 > 0.0):
            self._refuse("reference_strain_rate_per_s", "a finite reference strain rate > 0 /s", rate0)
        k0 = float(self.toe_stiffness)
        if not (math.isfinite(k0) and 0.0 <= k0 <= k):
            self._refuse("toe_stiffness_N_per_m", f"a toe slope in [0, k = {k:.6g}] N/m (the toe stiffens into the "
                         "linear region)", k0)
        at_yield = k * (x_y - x_t / 2.0) + k0 * x_t / 2.0
        if abs(f_y - at_yield) > _JOIN_RTOL * max(1.0, abs(f_y)):
            self._refuse("yield_force_N", f"k (x_y - x_t/2) + k0 x_t/2 = {at_yield:.12g} N, where the linear region "
                         "ends (regions that do not join are refused)", f_y)
        floor = f_y + k * (x_f - x_y) / 3.0
        if f_f < floor * (1.0 - _JOIN_RTOL):
            self._refuse("failure_force_N", f"a failure force >= F_y + k (x_f - x_y)/3 = {floor:.6g} N (below it the "
                         "traumatic region overshoots its peak)", f_f)

    def _refuse(self, key: str, allowed: str, got: float) -> None:
        raise InputError(self.name + key, allowed, got, self.source)

    @classmethod
    def from_fields(cls, obj: Mapping[str, object], name: str = "", source: str | None = None) -> FailureLaw:
        """The law of a mapping with :data:`FIELDS` (e.g. one JSON object)."""
        if not isinstance(obj, Mapping):
            raise InputError(name.rstrip(".") or "(top level)", "an object with " + ", ".join(FIELDS),
                             type(obj).__name__, source)
        got = []
        for key in (*FIELDS, *OPTIONAL_FIELDS):
            v = obj.get(key, OPTIONAL_FIELDS.get(key))
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise InputError(name + key, "a finite number", v, source)
            got.append(float(v))
        return cls(*got, name=name, source=source)

    def parameters(self) -> tuple[float, ...]:
        """The seven parameters in :data:`FIELDS` order (the order of ``MJJ_TENDON_LAW`` in ``layout.h``)."""
        return (float(self.toe_end), float(self.stiffness), float(self.yield_deflection), float(self.yield_force),
                float(self.failure_deflection), float(self.failure_force), float(self.decay))

    def as_dict(self) -> dict[str, float]:
        """:data:`FIELDS` and :data:`OPTIONAL_FIELDS` to values (JSON-ready)."""
        return {**dict(zip(FIELDS, self.parameters(), strict=True)), "rate_sensitivity": float(self.rate_sensitivity),
                "reference_strain_rate_per_s": float(self.reference_rate),
                "toe_stiffness_N_per_m": float(self.toe_stiffness)}

    def with_rate(self, rate_sensitivity: float, reference_rate: float = 0.5) -> FailureLaw:
        """The same law with a rate factor (checked)."""
        return dataclasses.replace(self, rate_sensitivity=rate_sensitivity, reference_rate=reference_rate)

    # -- evaluation
    def _traumatic_coefficients(self) -> tuple[float, float]:
        d = self.failure_deflection - self.yield_deflection
        df = self.failure_force - self.yield_force
        kd = self.stiffness * d
        return (3.0 * df - 2.0 * kd) / d ** 2, (kd - 2.0 * df) / d ** 3

    def intact(self, x: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """``E(x)`` and ``dE/dx``: the undamaged law (the table above, ``g = 1``)."""
        x = np.asarray(x, dtype=float)
        k, x_t, k0 = self.stiffness, self.toe_end, self.toe_stiffness
        c2, c3 = self._traumatic_coefficients()
        u = x - self.yield_deflection
        # (k − k₀) x / x_t on the toe only (elsewhere unused; a subnormal x_t must not overflow)
        toe_rise = (k - k0) * np.clip(x, 0.0, x_t) / x_t if x_t > 0.0 else np.zeros_like(x)
        region = np.select([x <= 0.0, x <= x_t, x <= self.yield_deflection, x <= self.failure_deflection],
                           [0, 1, 2, 3], 4)
        value = np.choose(region, [np.zeros_like(x), k0 * x + 0.5 * x * toe_rise,
                                   k * (x - 0.5 * x_t) + k0 * x_t / 2.0,
                                   self.yield_force + u * (k + u * (c2 + u * c3)),
                                   np.full_like(x, self.failure_force)])
        slope = np.choose(region, [np.zeros_like(x), k0 + toe_rise, np.full_like(x, k),
                                   k + u * (2.0 * c2 + 3.0 * c3 * u), np.zeros_like(x)])
        return value, slope

    def damage(self, x_max: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """``g(x_max)`` and its derivative."""
        past = np.clip(np.asarray(x_max, dtype=float) - self.failure_deflection, 0.0, None)
        g = np.exp(-((past / self.decay) ** 2))
        return g, -2.0 * past / self.decay ** 2 * g

    def rate(self, strain_rate: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """``s(ε̇)`` and ``ds/dε̇``."""
        r = np.asarray(strain_rate, dtype=float)
        fast = r > self.reference_rate
        r_used = np.where(fast, r, self.reference_rate)
        return 1.0 + self.rate_sensitivity * np.log(r_used / self.reference_rate), \
            np.where(fast, self.rate_sensitivity / r_used, 0.0)

    def evaluate(self, x: ArrayLike, x_max: ArrayLike, strain_rate: ArrayLike = 0.0
                 ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Force, ``dP/dx`` and ``dP/dε̇`` at ``x`` given the state ``x_max`` reached before it (loading where
        ``x ≥ x_max``: the state moves with ``x``, and the slope includes ``g'``)."""
        x = np.asarray(x, dtype=float)
        state = self.advance(x_max, x)
        e, de = self.intact(x)
        g, dg = self.damage(state)
        s, ds = self.rate(strain_rate)
        slope = g * de
        return s * g * e, s * np.where(x >= state, slope + dg * e, slope), ds * g * e

    def force(self, x: ArrayLike, x_max: ArrayLike, strain_rate: ArrayLike = 0.0) -> FloatArray:
        """Force only (:meth:`evaluate`)."""
        return self.evaluate(x, x_max, strain_rate)[0]

    def invert_intact(self, force: float) -> float:
        """The deflection at which the intact law carries ``force`` (a preload at the section 5.1 state, MODEL.md §8):
        the root of ``E(x) = force`` on ``[0, x_f]``, where ``E`` rises from 0 to ``F_f``; 0 for no force.

        Raises
        ------
        InputError
            If ``force`` is outside ``[0, F_f)`` (more than the ligament carries before it fails).
        """
        if not 0.0 <= force < self.failure_force:
            raise InputError(self.name + "initial_force", f"a preload in [0, {self.failure_force:.6g}) N (below the "
                             "law's failure force)", force, self.source)
        if force == 0.0:
            return 0.0
        return float(brentq(lambda x: float(self.intact(x)[0]) - force, 0.0, self.failure_deflection,
                            xtol=1e-300, rtol=4.0 * np.finfo(float).eps, maxiter=500))

    @staticmethod
    def advance(x_max: ArrayLike, x: ArrayLike) -> FloatArray:
        """The state after a sample at ``x``: ``max(x_max, x)``."""
        return np.maximum(np.asarray(x_max, dtype=float), np.asarray(x, dtype=float))

    def failed(self, x_max: ArrayLike) -> NDArray[np.bool_]:
        """Whether the state ``x_max`` lies past failure."""
        return np.asarray(x_max, dtype=float) > self.failure_deflection


def load_failure_law(path: str | Path, key: str | None = None) -> FailureLaw:
    """A law from a JSON file: its top-level object, or the object under ``key``; errors name the file."""
    p = str(path)
    try:
        obj = json.loads(Path(p).read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise InputError("(file)", "a readable JSON file", str(exc), p) from None
    if key is not None:
        if not isinstance(obj, Mapping) or key not in obj:
            raise InputError(key, "an object holding the law", "missing", p)
        return FailureLaw.from_fields(obj[key], f"{key}.", p)
    return FailureLaw.from_fields(obj, "", p)
