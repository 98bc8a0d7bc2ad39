"""Ligament laws through failure fitted on Mattucci's full quasi-static curves, per level (MODEL.md §18).

Calibration on element data: every law here is *fitted* on the Mattucci et al. (2012) quasi-static full curves
shipped in ``mjjoint/data/validation/mattucci_ligaments/quasi_static_full_curves.csv`` (curves the source leaves
out of its average are left out here too). A (ligament, level) with at least :data:`MIN_LEVEL_CURVES` curves is
fitted on that level's curves; one with fewer is given the law fitted on the ligament's curves of every level
pooled, and says so (``fitted_on``). A capsular curve counts its side (A, B) as a curve of its own.

Each law takes its curves' mean failure point and decay length, with its shape fitted to their mean curve
(:mod:`mjjoint.ligament.failure_fit`, "A group"), and is checked against the curves it was fitted on:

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
from mjjoint.validation.arc_corridor import ArcCorridor, ligament_corridor
from mjjoint.validation.corridor import Corridor, corridor
from mjjoint.validation.data import LigamentCurve, load_ligament_curves
from mjjoint.validation.failure_rates import RateCalibration, calibrate

__all__ = ["CHECK_STEP", "LAWS_FILE", "MIN_LEVEL_CURVES", "build", "check_law", "curves_by_group", "fit_group",
           "law_arc_corridor", "law_corridor", "main"]

MIN_LEVEL_CURVES = 2
"""Fewest curves of one level for a fit of that level's own (else: pooled over levels)."""
CHECK_STEP = 2.5e-4
"""Spacing of the corridor check [m] (0.25 mm)."""
_JOIN_GAP = 5e-4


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


def curves_by_group() -> dict[str, dict[str, list[tuple[str, np.ndarray, np.ndarray]]]]:
    """``{ligament: {level: [(label, x [m], F [N]), ...]}}`` of the shipped full curves not flagged by the source."""
    rising = load_ligament_curves()
    out: dict[str, dict[str, list[tuple[str, np.ndarray, np.ndarray]]]] = {}
    for c in load_ligament_curves(full=True):
        if c.excluded:
            continue
        x, f = _whole(c, rising)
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


def law_arc_corridor(law: FailureLaw, arc: ArcCorridor, sides: int = 1) -> tuple[Corridor, np.ndarray]:
    """The ARCGen corridor ``arc`` (mm, N) at the law's check points (:func:`_check_points`) and its failure
    deflection, last (once, where it is a check point; abscissae in m), and the law's intact force ``P(x, x)`` [N]
    there, per side (``sides``: the sides one element of the law stands for, against one side's curves)."""
    at = _check_points(law)
    if at.size == 0 or not np.isclose(at[-1], law.failure_deflection, rtol=0.0, atol=1e-12):
        at = np.append(at, law.failure_deflection)
    force = law.force(at, at) / sides
    return dataclasses.replace(arc.judge(at * 1e3, force), at=at), force


def _arc_check(law: FailureLaw, arc: ArcCorridor | None) -> dict[str, Any] | None:
    if arc is None:
        return None
    c, p = law_arc_corridor(law, arc)
    judged = np.isfinite(c.low)
    excursion = np.where(judged, np.maximum(np.clip(c.low - p, 0.0, None), np.clip(p - c.high, 0.0, None)), 0.0)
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


def fit_group(curves: list[tuple[str, np.ndarray, np.ndarray]]) -> tuple[FailureLaw, list[dict[str, Any]]]:
    """The group's law (module docstring) and each curve's own fit (R², RMS, parameters)."""
    fits = [fit_curve(x, f) for _, x, f in curves]
    per = [{"curve": label, "r2": fit.r2, "rms_N": fit.rms, **fit.law.as_dict()}
           for (label, _, _), fit in zip(curves, fits, strict=True)]
    start = characteristic_law(fits)
    at = _check_points(start)
    band = corridor(curves, at, min_specimens=2)
    ok = np.isfinite(band.mean)
    return fit_shape_to_band(start, at[ok], band.mean[ok], (band.high - band.low)[ok]), per


def build(progress=None) -> dict[str, Any]:
    """Fit and check every (ligament, level) of the shipped curves; the :data:`LAWS_FILE` object."""
    groups = curves_by_group()
    rates = calibrate()
    laws: dict[str, dict[str, Any]] = {}
    for lig in sorted(groups):
        levels = groups[lig]
        pooled_curves = [(f"{label} {lv}", x, f) for lv in sorted(levels) for label, x, f in levels[lv]]
        pooled: tuple[FailureLaw, list[dict[str, Any]]] | None = None
        for lv in sorted(levels):
            own = levels[lv]
            if len(own) >= MIN_LEVEL_CURVES:
                law, per = fit_group(own)
                on, checked, arc = "level", own, ligament_corridor(lig, lv)
            else:
                pooled = pooled or fit_group(pooled_curves)
                (law, per), on, checked, arc = pooled, "pooled", pooled_curves, ligament_corridor(lig, "pooled")
            cal = rates.get(lig)
            if isinstance(cal, RateCalibration):
                law = law.with_rate(cal.beta, cal.rates["quasi_static"])
            laws.setdefault(lig, {})[lv] = {
                "fitted_on": on, "curves": [c[0] for c in checked], **law.as_dict(),
                "check": check_law(law, checked, arc), "per_curve": per}
            if progress:
                progress(lig, lv, laws[lig][lv])
    return {
        "about": "Ligament laws through failure (MODEL.md §18), FITTED (calibration on element data) on Mattucci et "
                 "al. 2012 quasi-static full curves (quasi_static_full_curves.csv, README.md; curves flagged (x) by "
                 "the source left out): per level where the level has >= 2 curves, else pooled over every level of "
                 "the ligament ('fitted_on'). Law = the curves' mean failure point and decay length, its shape fitted "
                 "to their mean curve up to failure (mjjoint.ligament.failure_fit). 'check': the law against the "
                 "ARCGen 1 SD corridor of the same curves (corridors/, >= 3 curves; 'arcgen_corridor', the judged "
                 "check) every 0.25 mm up to its failure and at its failure point, beside the specimens' min-max "
                 "at fixed deflections every 0.25 mm up to its failure (>= 2 curves reaching; 'corridor'), and its "
                 "failure point against the specimens' peaks (within by construction: a mean). "
                 "rate_sensitivity: calibrated per ligament on the "
                 "quasi-static "
                 "and medium-rate failure forces (mjjoint.validation.failure_rates; the high rate is its prediction); "
                 "0 (quasi-static only) where the public copy has no medium-rate tests (A.L.L., capsular). "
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
