"""Rate dependence of ligament failure: calibrated on quasi-static + medium rate, predicted at high rate (issue 24).

Data: ``mjjoint/data/validation/mattucci_ligaments/rate_failure_points.csv``, Mattucci et al. (2012)'s failure force
and elongation per specimen at the quasi-static (0.5 /s), medium (20 /s) and high (150 or 250 /s) strain rates,
transcribed from the Results sheets of the source's spreadsheets (README.md there). The medium-rate sheets of the
anterior longitudinal and capsular ligaments are not in the public snapshot: those two ligaments get no rate
calibration.

Model (MODEL.md §18, "Rate"): the force of the law through failure scales with the logarithm of the strain
rate, deflections unchanged,

    P(x, x_max, ε̇) = s(ε̇) · P(x, x_max),      s(ε̇) = 1 + β ln(max(ε̇, ε̇_qs) / ε̇_qs),

so the failure force is ``s(ε̇) F_f`` and the failure deflection stays ``x_f``. ``β`` is calibrated per ligament,
pooled over levels (the medium-rate tests are 12–13 per ligament over six levels), on the mean failure forces:
``β = (F̄_medium / F̄_qs − 1) / ln(ε̇_medium / ε̇_qs)``. The high-rate mean failure force is then a prediction,
judged against the high-rate specimens' mean and range; the failure elongation's prediction is the
quasi-static mean (the model keeps deflections), judged the same way.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mjjoint.errors import InputError
from mjjoint.resources import data_path
from mjjoint.validation.data import _number, _rows

__all__ = ["RATES_FILE", "FailurePoint", "RateCalibration", "calibrate", "high_rate_of", "load_failure_points",
           "rate_factor"]

RATES_FILE = "validation/mattucci_ligaments/rate_failure_points.csv"
_COLUMNS = ("ligament", "rate", "specimen", "side", "level", "strain_rate_per_s", "failure_force_N",
            "failure_elongation_mm")
_RATES = ("quasi_static", "medium", "high")


@dataclass(frozen=True)
class FailurePoint:
    """One specimen's failure point at one rate (SI: m, N, 1/s; ``strain_rate`` NaN where the sheet has none)."""

    ligament: str
    rate: str
    specimen: str
    side: str
    level: str
    strain_rate: float
    force: float
    elongation: float


def load_failure_points(path: str | Path | None = None) -> list[FailurePoint]:
    """The failure points of :data:`RATES_FILE` (or ``path``); errors name the file, line and column."""
    p = Path(path) if path is not None else data_path(RATES_FILE)
    header, rows = _rows(p, _COLUMNS)
    out = []
    for lineno, cells in rows:
        r = dict(zip(header, cells, strict=True))
        if r["rate"] not in _RATES:
            raise InputError(f"rate (line {lineno})", f"one of {_RATES}", r["rate"], str(p))
        rate = _number(r["strain_rate_per_s"], "strain_rate_per_s", lineno, p) if r["strain_rate_per_s"] else math.nan
        out.append(FailurePoint(r["ligament"], r["rate"], r["specimen"], r["side"], r["level"], rate,
                                _number(r["failure_force_N"], "failure_force_N", lineno, p),
                                _number(r["failure_elongation_mm"], "failure_elongation_mm", lineno, p) * 1e-3))
    return out


def rate_factor(strain_rate, beta: float, reference_rate: float) -> np.ndarray:
    """``s(ε̇) = 1 + β ln(max(ε̇, ε̇_qs)/ε̇_qs)`` (module docstring)."""
    return 1.0 + beta * np.log(np.maximum(np.asarray(strain_rate, dtype=float), reference_rate) / reference_rate)


@dataclass(frozen=True)
class RateCalibration:
    """One ligament's rate calibration and its high-rate prediction (forces N, elongations mm, rates 1/s)."""

    ligament: str
    beta: float
    rates: dict[str, float]
    counts: dict[str, int]
    mean_force: dict[str, float]
    force_range: dict[str, tuple[float, float]]
    mean_elongation_mm: dict[str, float]
    elongation_range_mm: dict[str, tuple[float, float]]

    @property
    def predicted_high_force(self) -> float:
        """``s(ε̇_high) F̄_qs``."""
        return float(rate_factor(self.rates["high"], self.beta, self.rates["quasi_static"])
                     * self.mean_force["quasi_static"])

    def as_dict(self) -> dict[str, Any]:
        """The numbers, with the prediction's gap to the high-rate mean (N and %) and whether it lies in the range."""
        pred, mean = self.predicted_high_force, self.mean_force["high"]
        lo, hi = self.force_range["high"]
        e_pred, e_lo, e_hi = (self.mean_elongation_mm["quasi_static"], *self.elongation_range_mm["high"])
        return {"ligament": self.ligament, "beta": self.beta, "rates_per_s": self.rates, "specimens": self.counts,
                "mean_failure_force_N": self.mean_force, "failure_force_range_N": self.force_range,
                "mean_failure_elongation_mm": self.mean_elongation_mm,
                "high": {"role": "prediction", "failure_force_N": pred, "gap_N": pred - mean,
                         "gap_percent": 100.0 * (pred - mean) / mean, "within_range": bool(lo <= pred <= hi),
                         "failure_elongation_mm": e_pred,
                         "elongation_gap_mm": e_pred - self.mean_elongation_mm["high"],
                         "elongation_within_range": bool(e_lo <= e_pred <= e_hi)}}


def _nominal(points: list[FailurePoint]) -> float:
    rates = [p.strain_rate for p in points if math.isfinite(p.strain_rate)]
    values, counts = np.unique(np.round(rates, 6), return_counts=True)
    return float(values[np.argmax(counts)])


def high_rate_of(ligament: str, points: list[FailurePoint] | None = None) -> float:
    """The nominal strain rate [1/s] of ``ligament``'s high-rate tests (the most frequent one stated)."""
    points = points if points is not None else load_failure_points()
    return _nominal([p for p in points if p.ligament == ligament and p.rate == "high"])


def calibrate(points: list[FailurePoint] | None = None) -> dict[str, RateCalibration | str]:
    """Per ligament: the calibration, or why there is none (a rate without tests)."""
    points = points if points is not None else load_failure_points()
    out: dict[str, RateCalibration | str] = {}
    for lig in sorted({p.ligament for p in points}):
        by = {r: [p for p in points if p.ligament == lig and p.rate == r] for r in _RATES}
        missing = [r for r in _RATES if not by[r]]
        if missing:
            out[lig] = f"not calibrated: no {', '.join(missing)} tests in the public copy"
            continue
        rates = {r: _nominal(by[r]) for r in _RATES}
        force = {r: [p.force for p in by[r]] for r in _RATES}
        elong = {r: [p.elongation * 1e3 for p in by[r]] for r in _RATES}
        mean = {r: float(np.mean(force[r])) for r in _RATES}
        beta = (mean["medium"] / mean["quasi_static"] - 1.0) / math.log(rates["medium"] / rates["quasi_static"])
        out[lig] = RateCalibration(lig, beta, rates, {r: len(by[r]) for r in _RATES}, mean,
                                   {r: (float(min(force[r])), float(max(force[r]))) for r in _RATES},
                                   {r: float(np.mean(elong[r])) for r in _RATES},
                                   {r: (float(min(elong[r])), float(max(elong[r]))) for r in _RATES})
    return out


def main() -> None:
    """Print each ligament's calibration (quasi-static + medium) and high-rate prediction."""
    for lig, cal in calibrate().items():
        if isinstance(cal, str):
            print(f"{lig:24s} {cal}")
            continue
        h = cal.as_dict()["high"]
        n = cal.counts
        print(f"{lig:24s} beta {cal.beta:+.4f}  F_qs {cal.mean_force['quasi_static']:.0f} N (n {n['quasi_static']})"
              f"  F_med {cal.mean_force['medium']:.0f} N (n {n['medium']}, fitted)  high {cal.rates['high']:g}/s:"
              f" predicted {h['failure_force_N']:.0f} N vs mean {cal.mean_force['high']:.0f} N "
              f"[{cal.force_range['high'][0]:.0f}, {cal.force_range['high'][1]:.0f}] (gap {h['gap_N']:+.0f} N, "
              f"{h['gap_percent']:+.0f}%); elongation {h['failure_elongation_mm']:.2f} mm vs "
              f"{cal.mean_elongation_mm['high']:.2f} mm")


if __name__ == "__main__":
    main()
