"""Fit the ligament law through failure (MODEL.md §18, :mod:`mjjoint.law.failure`) to quasi-static tensile curves.

A curve is one specimen's force–deflection record to failure and beyond (SI: m, N). It is read on its monotone
envelope (samples whose deflection exceeds every earlier one) and resampled every :data:`STEP` so that a densely
sampled record weighs no more than a sparse one. On a monotone pull the state ``x_max`` equals ``x``, so the
loading curve ``P(x, x)`` is fitted.

**One specimen** (:func:`fit_curve`). Failure is the record's peak: ``(x_f, F_f)`` are the deflection and force of
its largest force, taken as measured (Mattucci et al. 2012 define failure so). The other parameters are fitted
by bounded least squares (scipy's trust-region-reflective ``least_squares``) on the force residual, written so
that every trial law is admissible: ``x_t = a x_f``, ``x_y = x_t + b (x_f − x_t)``, ``k₀ = c k``,
``F_f = F_y + r k (x_f − x_y)``, i.e. ``k = F_f / ((x_y − x_t/2 + c x_t/2) + r (x_f − x_y))``, and ``λ``, with
``a ∈ [0, 0.95]``, ``b ∈ [0.01, 0.99]``, ``r ∈ [1/3, 2/3]``, ``λ ≥ 0.01 mm``, and ``c = 0`` (the toe starts
with zero slope) unless the toe's initial slope is fitted too (``toe_slope``, ``c ∈ [0, 1]``);
``F_y = k (x_y − x_t/2) + k₀ x_t/2`` (the join).
``r ≥ 1/3`` is the law's no-overshoot bound; ``r ≤ 2/3`` makes the traumatic cubic concave (``c₂ ≤ 0``), so
that its slope falls from ``k`` at yield to 0 at failure: the tissue softens from yield on, which is what
"yield" means here.

**A group** (one ligament at one level, or pooled over levels): the group's law takes the mean of its specimens'
failure points ``(x_f, F_f)`` and decay lengths ``λ`` (:func:`characteristic_law`: a characteristic-point average in
the manner of Mattucci & Cronin 2015, which keeps the failure point sharp where a pointwise mean of curves failing
at different deflections would smear it), and then its shape ``(a, b, r)`` is fitted to the specimens' pointwise
mean curve up to that failure, each point weighted by the inverse width of the specimens' band there
(:func:`fit_shape_to_band`; the band comes from :mod:`mjjoint.validation.corridor`), ``c`` with them where the toe's
initial slope is fitted. Its failure point lies inside
the specimens' range of failure points by construction (a mean); whether the law lies inside the specimens'
corridor up to failure is a check, not a construction (:mod:`mjjoint.validation.failure_laws`).

Examples
--------
>>> from mjjoint.law.failure import FailureLaw
>>> true = FailureLaw(0.001, 1.0e5, 0.003, 250.0, 0.0045, 320.0, 0.002)
>>> x = np.linspace(0.0, 0.012, 481)
>>> fit = fit_curve(x, true.force(x, x))
>>> round(fit.law.yield_deflection * 1e3, 3), round(fit.law.stiffness), round(fit.law.decay * 1e3, 3)
(3.0, 100000, 2.0)
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares

from mjjoint.errors import InputError
from mjjoint.law.failure import FailureLaw

__all__ = ["BOUND_WEIGHT", "STEP", "CurveFit", "characteristic_law", "envelope_of", "fit_curve", "fit_shape_to_band",
           "law_of", "peak_of", "resample", "shape_of"]

FloatArray = NDArray[np.float64]
Curve = tuple[FloatArray, FloatArray]

STEP = 5e-5
"""Resampling step of a curve [m] (0.05 mm)."""
BOUND_WEIGHT = 100.0
"""Weight [1/N] of a corridor excursion in a bounded fit (:func:`fit_shape_to_band`): 1 N outside weighs as much as
100 band widths of misfit to the mean."""
_LOWER = np.array([0.0, 0.01, 1.0 / 3.0, 1e-5, 0.0])  # a, b, r, λ [m], c
_UPPER = np.array([0.95, 0.99, 2.0 / 3.0, np.inf, 1.0])


def envelope_of(x: FloatArray, F: FloatArray) -> Curve:
    """The samples whose deflection exceeds every earlier one (the record's jitter cannot fold it back)."""
    x = np.asarray(x, dtype=float)
    F = np.asarray(F, dtype=float)
    keep = np.ones(x.size, dtype=bool)
    keep[1:] = x[1:] > np.maximum.accumulate(x)[:-1]
    return x[keep], F[keep]


def resample(x: FloatArray, F: FloatArray, step: float = STEP) -> Curve:
    """The envelope of a curve read every ``step`` from its first to its last deflection (linear interpolation)."""
    xe, fe = envelope_of(x, F)
    if xe.size < 2 or not np.all(np.isfinite(xe)) or not np.all(np.isfinite(fe)):
        raise InputError("curve", "at least 2 finite samples with increasing deflection", xe.size)
    grid = np.arange(xe[0], xe[-1] + 0.5 * step, step)
    return grid, np.interp(grid, xe, fe)


def peak_of(x: FloatArray, F: FloatArray) -> tuple[float, float]:
    """The deflection and force of a curve's largest force (its failure point)."""
    i = int(np.argmax(F))
    return float(x[i]), float(F[i])


def law_of(x_f: float, f_f: float, shape: Sequence[float]) -> FailureLaw:
    """The law with failure point ``(x_f, F_f)`` and shape ``(a, b, r, λ, c)`` (module docstring; ``c`` 0 where the
    shape has four numbers)."""
    a, b, r, lam, c = (*(float(v) for v in shape), 0.0)[:5]
    x_t = a * x_f
    x_y = x_t + b * (x_f - x_t)
    k = f_f / ((x_y - 0.5 * x_t + 0.5 * c * x_t) + r * (x_f - x_y))
    k0 = min(c * k, k)
    return FailureLaw(x_t, k, x_y, k * (x_y - 0.5 * x_t) + 0.5 * k0 * x_t, x_f, f_f, lam, toe_stiffness=k0)


def shape_of(law: FailureLaw) -> FloatArray:
    """``(a, b, r, λ, c)`` of a law (the inverse of :func:`law_of` at its failure point)."""
    x_t, x_y, x_f = law.toe_end, law.yield_deflection, law.failure_deflection
    r = (law.failure_force - law.yield_force) / (law.stiffness * (x_f - x_y))
    return np.array([x_t / x_f, (x_y - x_t) / (x_f - x_t), r, law.decay, law.toe_stiffness / law.stiffness])


@dataclass(frozen=True)
class CurveFit:
    """The law through failure fitted to one curve.

    Attributes
    ----------
    law : FailureLaw
    rms : float
        Force residual RMS on the resampled curve [N].
    r2 : float
        Coefficient of determination there.
    n : int
        Resampled points.
    """

    law: FailureLaw
    rms: float
    r2: float
    n: int


def fit_curve(x: FloatArray, F: FloatArray, step: float = STEP, toe_slope: bool = False) -> CurveFit:
    """Fit the law through failure to one monotone pull (module docstring, "One specimen").

    Parameters
    ----------
    x, F : ndarray
        Deflection [m] and force [N], to failure and past it.
    step : float
        Resampling step [m].
    toe_slope : bool
        Fit the toe's initial slope ``k₀ = c k`` too (else ``k₀ = 0``).

    Raises
    ------
    InputError
        A curve of fewer than 2 usable samples, or one whose peak is at or below zero deflection or force.
    """
    xs, fs = resample(x, F, step)
    x_f, f_f = peak_of(xs, fs)
    if not (x_f > 0.0 and f_f > 0.0):
        raise InputError("curve", "a peak at a positive deflection and force", (x_f, f_f))
    after = (xs > x_f) & (fs < f_f / np.e)
    lam0 = float(xs[after][0] - x_f) if np.any(after) else max(float(xs[-1] - x_f), 1e-3)
    free = slice(0, 5 if toe_slope else 4)
    lower, upper = _LOWER[free], _UPPER[free]
    theta0 = np.clip(np.array([0.2, 0.6, 0.5, max(lam0, 1e-4), 0.25])[free], lower, upper)

    def residual(theta: FloatArray) -> FloatArray:
        return law_of(x_f, f_f, theta).force(xs, xs) - fs

    res = least_squares(residual, theta0, bounds=(lower, upper), x_scale=np.array([0.1, 0.1, 0.1, lam0, 0.1])[free],
                        method="trf", xtol=1e-10, ftol=1e-10, max_nfev=2000)
    r = residual(res.x)
    sst = float(np.sum((fs - fs.mean()) ** 2))
    return CurveFit(law_of(x_f, f_f, res.x), float(np.sqrt(np.mean(r * r))),
                    1.0 - float(r @ r) / sst if sst > 0 else float("nan"), int(xs.size))


def characteristic_law(fits: Sequence[CurveFit]) -> FailureLaw:
    """The mean failure point and the mean shape ``(a, b, r, λ, c)`` of the specimens' fits (module docstring)."""
    if not fits:
        raise InputError("curves", "at least one fitted curve", 0)
    x_f = float(np.mean([f.law.failure_deflection for f in fits]))
    f_f = float(np.mean([f.law.failure_force for f in fits]))
    return law_of(x_f, f_f, np.mean([shape_of(f.law) for f in fits], axis=0))


def fit_shape_to_band(start: FailureLaw, x: FloatArray, mean: FloatArray, width: FloatArray,
                      toe_slope: bool = False, excursion: Callable[[FailureLaw], FloatArray] | None = None
                      ) -> FailureLaw:
    """``start``'s failure point and ``λ`` with ``(a, b, r)`` fitted to a band's mean curve (module docstring), and
    ``c`` with them where ``toe_slope`` (else ``start``'s, 0 for a start fitted without it).

    Parameters
    ----------
    start : FailureLaw
        The group's characteristic law (:func:`characteristic_law`): keeps its ``x_f``, ``F_f`` and ``λ``.
    x, mean, width : ndarray
        Deflections [m] up to ``x_f``, the specimens' mean force and the band's width (max − min) there [N]; the
        residual at each point is divided by ``max(width, 1 N)``.
    toe_slope : bool
        Fit ``c`` (the toe's initial slope) with ``(a, b, r)``.
    excursion : callable, optional
        Bounds on the fit: a trial law's excursions outside a corridor [N] (0 inside), each added to the residual
        times :data:`BOUND_WEIGHT` (a corridor-bounded fit).
    """
    x, mean, width = (np.asarray(v, dtype=float) for v in (x, mean, width))
    if x.size < 3:
        return start
    shape0 = shape_of(start)
    x_f, f_f = start.failure_deflection, start.failure_force
    weight = 1.0 / np.maximum(width, 1.0)
    free = [0, 1, 2, 4] if toe_slope else [0, 1, 2]
    lower, upper = _LOWER[free], _UPPER[free]

    def shape(theta: FloatArray) -> FloatArray:
        out = shape0.copy()
        out[free] = theta
        return out

    def residual(theta: FloatArray) -> FloatArray:
        law = law_of(x_f, f_f, shape(theta))
        misfit = (law.force(x, x) - mean) * weight
        return misfit if excursion is None else np.concatenate([misfit, BOUND_WEIGHT * excursion(law)])

    res = least_squares(residual, np.clip(shape0[free], lower, upper), bounds=(lower, upper),
                        method="trf", xtol=1e-10, ftol=1e-10, max_nfev=2000)
    return law_of(x_f, f_f, shape(res.x))
