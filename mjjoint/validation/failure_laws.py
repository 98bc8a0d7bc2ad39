"""Ligament laws through failure fitted on Mattucci's full quasi-static curves, per level (MODEL.md §18).

Calibration on element data: every law here is *fitted* on the Mattucci et al. (2012) quasi-static full curves
shipped in ``mjjoint/data/validation/mattucci_ligaments/quasi_static_full_curves.csv`` (curves the source leaves
out of its average are left out here too). A (ligament, level) with at least :data:`MIN_LEVEL_CURVES` curves is
fitted on that level's curves; one with fewer is given the law fitted on the ligament's curves of every level
pooled, and says so (``fitted_on``). A capsular curve counts its side (A, B) as a curve of its own.

Each law takes its curves' mean failure point and decay length, with its shape fitted to their mean curve
(:mod:`mjjoint.ligament.failure_fit`, "A group"). **The toe rule** (:func:`fit_and_check`): the toe starts with
zero slope; where that law leaves its ARCGen corridor (below), it is fitted again with the toe's initial slope
``k₀`` free as well and the corridor as the bounds of its fit to the mean curve (excursions penalised, as the Eq 2.1
fits are corridor-bounded), and the refit is kept where fewer of its points lie outside (the simpler law on a
tie). The entry's ``toe`` records the points outside either way. Each law is checked against the curves it was
fitted on:

* ``corridor``: the specimens' range (min–max) every :data:`CHECK_STEP` from ``CHECK_STEP`` up to the law's failure
  deflection, where at least 2 curves reach (:func:`mjjoint.validation.corridor.corridor`); the law's force
  ``P(x, x)`` is inside or outside, and the largest excursion outside is reported in N;
* ``arcgen_corridor``: the judged check. The ARCGen 1 SD corridor of the same curves (the level's, or the pooled
  one; shipped where there are at least 3 curves, :mod:`mjjoint.validation.arc_corridor`) at the same points and at
  the law's failure point ``(x_f, F_f)``; inside or outside, the largest excursion in N. The range at fixed
  deflections above is kept beside it: near the mean failure deflection it lies below the mean failure force, which
  no single curve passes there (the module docstring of :mod:`mjjoint.validation.arc_corridor`);
* ``failure``: the law's failure deflection and force against the specimens' range of peaks (the law takes
  the specimens' mean, so this holds by construction; it is reported, not claimed as a test).

Where its high-rate curves have a corridor, an entry's ``high_rate`` is the rate factor's prediction
(:func:`high_rate_check`): the law at the high-rate tests' strain rate against the ARCGen corridor of the
high-rate full curves, at the same points (the A.L.L.'s and the capsules', without a rate factor: their
quasi-static laws there).

Each law carries its ligament's rate sensitivity ``β`` where one is calibrated (:mod:`mjjoint.validation.failure_rates`;
0 otherwise).

``python -m mjjoint.validation.failure_laws`` writes :data:`LAWS_FILE` (completely or not at all) and prints the
table.
"""

from __future__ import annotations

import dataclasses
import json
import os
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from mjjoint.law.failure import LAWS_FILE, FailureLaw
from mjjoint.ligament.failure_fit import characteristic_law, fit_curve, fit_shape_to_band, peak_of
from mjjoint.resources import data_path
from mjjoint.validation.arc_corridor import HIGH_RATE, QUASI_STATIC, ArcCorridor, ligament_corridor
from mjjoint.validation.corridor import Corridor, corridor
from mjjoint.validation.data import LIGAMENT_HIGH_RATE_FILE, LigamentCurve, load_ligament_curves
from mjjoint.validation.elements import POOLED
from mjjoint.validation.failure_rates import RateCalibration, calibrate, high_rate_of

__all__ = ["CHECK_STEP", "LAWS_FILE", "MIN_LEVEL_CURVES", "build", "check_law", "curves_by_group", "fit_and_check",
           "fit_group", "high_rate_check", "law_arc_corridor", "law_corridor", "main"]

MIN_LEVEL_CURVES = 2
"""Fewest curves of one level for a fit of that level's own (else: pooled over levels)."""
CHECK_STEP = 2.5e-4
"""Spacing of the corridor check [m] (0.25 mm)."""
_JOIN_GAP = 5e-4
BOUND_MARGIN = 0.01
"""[N] A bounded fit keeps its law this far inside the corridor (a penalised least squares leaves its bounds by a
trade-off of order 1e-4 N)."""


def _whole(full: LigamentCurve, rising: list[LigamentCurve]) -> tuple[np.ndarray, np.ndarray]:
    """A full curve; where it starts past :data:`_JOIN_GAP` (the source's capsular C090033 A C3-C4 holds only its
    post-peak part, README), its "No Failure" curve's samples below that start are put in front."""
    x, f = full.deflection, full.force
    if x[0] <= _JOIN_GAP:
        return x, f
    part = next(c for c in rising if (c.ligament, c.specimen, c.side, c.level)
                == (full.ligament, full.specimen, full.side, full.level))
    below = part.deflection < x[0]
    return np.concatenate([part.deflection[below], x]), np.concatenate([part.force[below], f])


def curves_by_group(rate: str = QUASI_STATIC) -> dict[str, dict[str, list[tuple[str, np.ndarray, np.ndarray]]]]:
    """``{ligament: {level: [(label, x [m], F [N]), ...]}}`` of the shipped full curves not flagged by the source, at
    ``rate`` (:data:`QUASI_STATIC`, the default, or :data:`HIGH_RATE`)."""
    out: dict[str, dict[str, list[tuple[str, np.ndarray, np.ndarray]]]] = {}
    if rate == QUASI_STATIC:
        rising = load_ligament_curves()
        full = [(c, *_whole(c, rising)) for c in load_ligament_curves(full=True)]
    else:  # every high-rate curve starts at zero deflection (README): nothing to join
        full = [(c, c.deflection, c.force) for c in load_ligament_curves(data_path(LIGAMENT_HIGH_RATE_FILE))]
    for c, x, f in full:
        if c.excluded:
            continue
        out.setdefault(c.ligament, {}).setdefault(c.level, []).append((f"{c.specimen}{c.side}", x, f))
    return out


def _check_points(law: FailureLaw) -> np.ndarray:
    """Every :data:`CHECK_STEP` from ``CHECK_STEP`` up to the law's failure deflection."""
    return np.arange(1, int(np.floor(law.failure_deflection / CHECK_STEP + 1e-9)) + 1) * CHECK_STEP


def law_corridor(law: FailureLaw, curves: list[tuple[str, np.ndarray, np.ndarray]],
                 min_specimens: int = 2) -> tuple[Corridor, np.ndarray]:
    """The specimens' corridor of ``curves`` at the law's check points (:func:`_check_points`, up to its failure
    deflection) and the law's intact force ``P(x, x)`` [N] there."""
    at = _check_points(law)
    return corridor(curves, at, min_specimens=min_specimens), law.force(at, at)


def law_arc_corridor(law: FailureLaw, arc: ArcCorridor, sides: int = 1, strain_rate: float = 0.0
                     ) -> tuple[Corridor, np.ndarray]:
    """The ARCGen corridor ``arc`` (mm, N) at the law's check points (:func:`_check_points`) and its failure
    deflection, last (once, where it is a check point; abscissae in m), and the law's intact force ``P(x, x)`` [N]
    there at ``strain_rate`` [1/s] (0: quasi-static), per side (``sides``: the sides one element of the law stands
    for, against one side's curves)."""
    at = _check_points(law)
    if at.size == 0 or not np.isclose(at[-1], law.failure_deflection, rtol=0.0, atol=1e-12):
        at = np.append(at, law.failure_deflection)
    force = law.force(at, at, strain_rate) / sides
    return dataclasses.replace(arc.judge(at * 1e3, force), at=at), force


def _arc_check(law: FailureLaw, arc: ArcCorridor | None, strain_rate: float = 0.0) -> dict[str, Any] | None:
    if arc is None:
        return None
    c, p = law_arc_corridor(law, arc, strain_rate=strain_rate)
    judged = np.isfinite(c.low)
    excursion = _excursions(c, p)
    outside = excursion > 0.0
    return {"file": Path(arc.source).name, "curves": arc.curves, "points": int(judged.sum()),
            "inside": int((judged & ~outside).sum()), "largest_excursion_N": float(excursion.max(initial=0.0)),
            "outside_at_mm": [round(float(v) * 1e3, 3) for v in c.at[outside]],
            "failure_point": {"low_N": float(c.low[-1]), "high_N": float(c.high[-1]),
                              "inside": bool(judged[-1] and not outside[-1])}}


def check_law(law: FailureLaw, curves: list[tuple[str, np.ndarray, np.ndarray]],
              arc: ArcCorridor | None = None) -> dict[str, Any]:
    """The corridor and failure checks of ``law`` against ``curves`` and their ARCGen corridor ``arc`` (module
    docstring; no ``arcgen_corridor`` entry without one)."""
    c, p = law_corridor(law, curves)
    at = c.at
    judged = np.isfinite(c.low)
    below = np.clip(c.low - p, 0.0, None)
    above = np.clip(p - c.high, 0.0, None)
    outside = judged & ((below > 0.0) | (above > 0.0))
    peaks = np.array([peak_of(x, f) for _, x, f in curves])
    worst = float(np.max(np.where(judged, np.maximum(below, above), 0.0), initial=0.0))
    arc_check = _arc_check(law, arc)
    return {
        **({"arcgen_corridor": arc_check} if arc_check else {}),
        "corridor": {"points": int(judged.sum()), "inside": int((judged & ~outside).sum()),
                     "largest_excursion_N": worst,
                     "outside_at_mm": [round(float(v) * 1e3, 3) for v in at[outside]]},
        "failure": {"deflection_mm": law.failure_deflection * 1e3, "force_N": law.failure_force,
                    "specimens_deflection_mm": [float(peaks[:, 0].min()) * 1e3, float(peaks[:, 0].max()) * 1e3],
                    "specimens_force_N": [float(peaks[:, 1].min()), float(peaks[:, 1].max())],
                    "within_range": bool(peaks[:, 0].min() <= law.failure_deflection <= peaks[:, 0].max()
                                         and peaks[:, 1].min() <= law.failure_force <= peaks[:, 1].max())},
    }


def high_rate_check(law: FailureLaw, ligament: str, level: str, fitted_on: str, strain_rate: float
                    ) -> dict[str, Any] | None:
    """The law at the high strain rate against the ARCGen corridor of the high-rate full curves (the prediction of its
    rate factor; a law without one is its quasi-static self there): the level's corridor for a law of the level's
    own, the pooled one for a pooled law; the points and the record of :func:`check_law`'s ``arcgen_corridor``, with
    the strain rate. None without such a corridor."""
    arc = ligament_corridor(ligament, level if fitted_on == "level" else POOLED, HIGH_RATE)
    check = _arc_check(law, arc, strain_rate)
    return None if check is None else {"strain_rate_per_s": strain_rate, **check}


def fit_group(curves: list[tuple[str, np.ndarray, np.ndarray]], toe_slope: bool = False,
              arc: ArcCorridor | None = None) -> tuple[FailureLaw, list[dict[str, Any]]]:
    """The group's law (module docstring) and each curve's own fit (R², RMS, parameters); the toe's initial slope
    fitted too where ``toe_slope``, and the fit to the mean curve bounded by the ARCGen corridor ``arc`` where one is
    given (its excursions at the check points of :func:`law_arc_corridor` penalised)."""
    fits = [fit_curve(x, f, toe_slope=toe_slope) for _, x, f in curves]
    per = [{"curve": label, "r2": fit.r2, "rms_N": fit.rms, **fit.law.as_dict()}
           for (label, _, _), fit in zip(curves, fits, strict=True)]
    start = characteristic_law(fits)
    at = _check_points(start)
    band = corridor(curves, at, min_specimens=2)
    ok = np.isfinite(band.mean)
    bounded = None if arc is None else lambda law: _excursions(*law_arc_corridor(law, arc), margin=BOUND_MARGIN)
    return fit_shape_to_band(start, at[ok], band.mean[ok], (band.high - band.low)[ok], toe_slope=toe_slope,
                             excursion=bounded), per


def _excursions(c: Corridor, p: np.ndarray, margin: float = 0.0) -> np.ndarray:
    """How far [N] the values ``p`` lie outside the corridor ``c`` narrowed by ``margin`` on each side (0 inside and
    where it is not judged)."""
    judged = np.isfinite(c.low)
    below, above = np.clip(c.low + margin - p, 0.0, None), np.clip(p - c.high + margin, 0.0, None)
    return np.where(judged, np.maximum(below, above), 0.0)


def _outside(check: dict[str, Any]) -> int | None:
    """The points of a law's ARCGen check outside its corridor (None: no corridor)."""
    arc = check.get("arcgen_corridor")
    return None if arc is None else arc["points"] - arc["inside"]


def fit_and_check(curves: list[tuple[str, np.ndarray, np.ndarray]], arc: ArcCorridor | None
                  ) -> tuple[FailureLaw, list[dict[str, Any]], dict[str, Any]]:
    """The group's law by the toe rule (module docstring), each curve's fit, and the toe's record.

    The law with a zero-slope toe is fitted first; where it leaves the ARCGen corridor ``arc``, the law is fitted
    again with the toe's initial slope and the corridor as its bounds, and kept where fewer points are outside (the
    simpler law on a tie)."""
    law, per = fit_group(curves)
    outside = _outside(check_law(law, curves, arc))
    record: dict[str, Any] = {"initial_slope": False, "zero_slope_outside": outside}
    if outside:
        sloped, sloped_per = fit_group(curves, toe_slope=True, arc=arc)
        sloped_outside = _outside(check_law(sloped, curves, arc))
        record["initial_slope_outside"] = sloped_outside
        if sloped_outside is not None and sloped_outside < outside:
            law, per, record["initial_slope"] = sloped, sloped_per, True
    return law, per, record


def build(progress=None) -> dict[str, Any]:
    """Fit and check every (ligament, level) of the shipped curves; the :data:`LAWS_FILE` object."""
    groups = curves_by_group()
    rates = calibrate()
    laws: dict[str, dict[str, Any]] = {}
    for lig in sorted(groups):
        levels = groups[lig]
        pooled_curves = [(f"{label} {lv}", x, f) for lv in sorted(levels) for label, x, f in levels[lv]]
        pooled: tuple[FailureLaw, list[dict[str, Any]], dict[str, Any]] | None = None
        high_rate = high_rate_of(lig)
        for lv in sorted(levels):
            own = levels[lv]
            if len(own) >= MIN_LEVEL_CURVES:
                on, checked, arc = "level", own, ligament_corridor(lig, lv)
                law, per, toe = fit_and_check(own, arc)
            else:
                on, checked, arc = POOLED, pooled_curves, ligament_corridor(lig, POOLED)
                pooled = pooled or fit_and_check(pooled_curves, arc)
                law, per, toe = pooled
            cal = rates.get(lig)
            if isinstance(cal, RateCalibration):
                law = law.with_rate(cal.beta, cal.rates["quasi_static"])
            high = high_rate_check(law, lig, lv, on, high_rate)
            laws.setdefault(lig, {})[lv] = {
                "fitted_on": on, "curves": [c[0] for c in checked], **law.as_dict(),
                "check": check_law(law, checked, arc), **({"high_rate": high} if high else {}), "toe": toe,
                "per_curve": per}
            if progress:
                progress(lig, lv, laws[lig][lv])
    return {
        "about": "Ligament laws through failure (MODEL.md §18), FITTED (calibration on element data) on Mattucci et "
                 "al. 2012 quasi-static full curves (quasi_static_full_curves.csv, README.md; curves flagged (x) by "
                 "the source left out): per level where the level has >= 2 curves, else pooled over every level of "
                 "the ligament ('fitted_on'). Law = the curves' mean failure point and decay length, its shape fitted "
                 "to their mean curve up to failure (mjjoint.ligament.failure_fit), its toe starting with zero slope "
                 "unless that law leaves its ARCGen corridor: then fitted again with the toe's initial slope, bounded "
                 "by that corridor, and kept "
                 "where fewer points are outside ('toe': the points outside either way). 'check': the law against the "
                 "ARCGen 1 SD corridor of the same curves (corridors/, >= 3 curves; 'arcgen_corridor', the judged "
                 "check) every 0.25 mm up to its failure and at its failure point, beside the specimens' min-max "
                 "at fixed deflections every 0.25 mm up to its failure (>= 2 curves reaching; 'corridor'), and its "
                 "failure point against the specimens' peaks (within by construction: a mean). "
                 "rate_sensitivity: calibrated per ligament on the "
                 "quasi-static "
                 "and medium-rate failure forces (mjjoint.validation.failure_rates; the high rate is its prediction); "
                 "0 (quasi-static only) where the public copy has no medium-rate tests (A.L.L., capsular). "
                 "'high_rate' (where the high-rate curves have a corridor): the law at the high-rate tests' strain "
                 "rate (its rate factor; none for the A.L.L. and capsular) against the ARCGen corridor of the "
                 "high-rate full curves (its level's, or pooled for a pooled law; a prediction). "
                 "Written by python -m mjjoint.validation.failure_laws.",
        "units": "SI (m, N/m, N) in the law fields; mm and N in 'check'",
        "laws": laws,
    }


def _row(lig: str, lv: str, entry: dict[str, Any]) -> str:
    c, f = entry["check"]["corridor"], entry["check"]["failure"]
    a = entry["check"].get("arcgen_corridor")
    arc = (f"ARCGen {a['inside']:2d}/{a['points']:2d} worst {a['largest_excursion_N']:5.1f} N" if a
           else "ARCGen  -    (< 3 curves)   ")
    return (f"{lig:24s} {lv:6s} {entry['fitted_on']:6s} {len(entry['curves']):2d}  {arc}  min-max {c['inside']:2d}/"
            f"{c['points']:2d} worst {c['largest_excursion_N']:6.1f} N  failure {f['deflection_mm']:.2f} mm "
            f"[{f['specimens_deflection_mm'][0]:.2f}, {f['specimens_deflection_mm'][1]:.2f}]  {f['force_N']:.0f} N "
            f"[{f['specimens_force_N'][0]:.0f}, {f['specimens_force_N'][1]:.0f}]")


def main() -> None:
    """Write :data:`LAWS_FILE` and print one line per (ligament, level)."""
    obj = build(progress=lambda lig, lv, e: print(_row(lig, lv, e), file=sys.stderr))
    path = data_path("validation/mattucci_ligaments/README.md").parent / LAWS_FILE.rsplit("/", 1)[1]
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
    with os.fdopen(fd, "w", encoding="utf-8") as fh:
        json.dump(obj, fh, indent=1)
        fh.write("\n")
    os.chmod(tmp, 0o644)
    os.replace(tmp, path)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
