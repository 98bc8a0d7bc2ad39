"""Build the physiological C7–T1 joint (``mjjoint/data/c7t1_physiological.json``, ``assets/c7t1_physio.xml``).

The same model structure as the paper's joint (two vertebrae, two disc point loads, three ligament groups,
the parabolic facet contact, the MODEL.md §12 geometry), with its constants replaced, in two separate
calibrations, each on its own data:

1. **ligaments** (element level only): each ligament group's Eq 2.1 constants by the project's own fit
   (:func:`mjjoint.ligament.fit.fit_records`, the code behind ``mjjoint fit``) to its Mattucci C7–T1 curves, each
   specimen's curve resampled at :data:`RESAMPLE_POINTS` deflections spaced geometrically from
   :data:`RESAMPLE_START_MM` to the end of the element test's range (every specimen weighs the same whatever
   its sampling rate, and the toe region, where the forces are small, weighs as much as the steep part;
   with equally spaced samples the posterior arch's fit misses its whole toe, docs/VALIDATION.md §5), pooled,
   by least squares **subject to the group's element corridor** (:func:`element_bounds`: the static law
   inside the specimens' range at the element test's deflections; plain least squares overshoots the
   stiffest arch specimen at 2.5 and 2.75 mm). This is calibration on the element data the fit uses
   anyway; the element comparisons of ``mjjoint validate`` are "fitted", never proof.
   Quasi-static monotone records cannot identify A5 (the fit warns), so A5 = 0: the velocity term is off in
   this joint. The posterior-arch group
   keeps the paper's grouping (flavum + interspinous, MODEL.md §1) because the paper's geometry has one
   posterior-arch line; it is fitted to the per-specimen sums.
2. **disc**: one factor ``s`` on the paper's disc constants A2..A4 (A1 kept), chosen by least squares of the
   segment test's flexion rotation against the **mean of the C7–T1 flexion specimens** at the check moments
   (2 and 3.5 N·m), nothing else; where the bilateral facet would pull, the flexion rotation is the one with
   unilateral facets (:func:`mjjoint_reference.quasistatic.unilateral.solve_unilateral_history`). Extension, the element
   data of other levels and everything else are predictions.

Slack is on (tension-only ligaments, compression-only disc, MODEL.md §5); the ligaments carry
:data:`LIGAMENT_PRELOAD_N` at the neutral state. Run ``python -m mjjoint.tools.physiological`` to rebuild
both files; ``tests/tools/test_physiological.py`` checks that the shipped file is what this gives.
"""

from __future__ import annotations

import copy
import json
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
from scipy.optimize import minimize_scalar

from mjjoint import units as unit_conversion
from mjjoint.ligament.fit import ForceBounds, IdentifiabilityWarning, fit_records
from mjjoint.ligament.records import Record
from mjjoint.validation.corridor import corridor, monotone_envelope, sample_curve
from mjjoint.validation.data import load_ligament_curves, load_segment_curves
from mjjoint.validation.elements import ELEMENT_DATA, LEVEL, MIN_SPECIMENS, data_curves, grid_for

RESAMPLE_START_MM = 0.0625
RESAMPLE_POINTS = 40
LIGAMENT_PRELOAD_N = 1.0
DISC_SCALE_BOUNDS = (1e-3, 0.2)
LIGAMENTS = ("anterior_longitudinal_ligament", "posterior_longitudinal_ligament", "posterior_arch_ligaments")
JOINT_FILE = "c7t1_physiological.json"
SCENE_FILE = "c7t1_physio.xml"


def element_bounds(data) -> ForceBounds:
    """The element test's corridor (:mod:`.elements`: specimens' range every 0.25 mm) as fit bounds (SI)."""
    grid = grid_for(data)
    band = corridor(data, grid, MIN_SPECIMENS)
    k = band.defined()
    return ForceBounds(grid[k], band.low[k], band.high[k])


def ligament_records(name: str, curves=None, level: str = LEVEL) -> tuple[list[Record], ForceBounds | None, float]:
    """One ligament group's fit records (SI) at ``level``, its element corridor as bounds and its data range's
    end [m].

    Each specimen's curve resampled at :data:`RESAMPLE_POINTS` deflections spaced geometrically from
    :data:`RESAMPLE_START_MM` to the end of the element test's range (zero velocity: quasi-static). With fewer
    than :data:`MIN_SPECIMENS` specimens there is no corridor (bounds None) and the range ends where every
    specimen's record reaches.

    Raises
    ------
    ValueError
        No specimen of that group at that level.
    """
    data = data_curves(curves if curves is not None else load_ligament_curves(), ELEMENT_DATA[name], level)
    if not data:
        raise ValueError(f"no {name} data at {level}")
    grid = grid_for(data)
    if grid.size:
        top, bounds = float(grid[-1]), element_bounds(data)
    else:
        top, bounds = float(min(monotone_envelope(x, y)[0][-1] for _, x, y in data)), None
    at = np.geomspace(RESAMPLE_START_MM * 1e-3, top, RESAMPLE_POINTS)
    records = []
    for label, x, y in data:
        f = sample_curve(x, y, at)
        k = np.isfinite(f)
        records.append(Record(label, np.arange(int(k.sum()), dtype=float), at[k], f[k], np.zeros(int(k.sum()))))
    return records, bounds, top


def ligament_fit(name: str, curves=None, level: str = LEVEL):
    """The pooled fit (:class:`mjjoint.ligament.fit.LawFit`, SI) of one ligament group at ``level`` and its data
    range [m].

    Least squares subject to the group's element corridor (:func:`element_bounds`, ``within`` of
    :func:`mjjoint.ligament.fit.fit_records`) where the level has one; where plain least squares stays inside,
    it is the same fit.
    """
    records, bounds, top = ligament_records(name, curves, level)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IdentifiabilityWarning)  # A5: see the module docstring
        report = fit_records(records, units=unit_conversion.SI, within=bounds)
    return report.pooled, (0.0, top)


def _with_disc_scale(joint: dict, base: list[list[float]], s: float) -> dict:
    j = copy.deepcopy(joint)
    discs = [e for e in j["elements"] if e["kind"] == "compression"]
    for e, c in zip(discs, base, strict=True):
        e["constants"] = [c[0], c[1] * s, c[2] * s, c[3] * s, 0.0]
    return j


def disc_objective(joint: dict, base: list[list[float]], s: float, targets: dict[float, float]) -> float:
    """Sum of squared differences [deg²] of the flexion rotations from the ``targets`` (moment → mean)."""
    from mjjoint.validation.segment import reference_unilateral, run_reference
    from mjjoint_reference import parse_joint

    j = parse_joint(_with_disc_scale(joint, base, s))
    run = run_reference(j, "flexion")
    if np.any(run.facet_force < 0.0):  # the facets would pull: the physical answer has them apart
        rotation = reference_unilateral(j, run)[0]
        run = replace(run, rotation=rotation)
    r = np.array([run.rotation_at(m) for m in targets])
    if not np.all(np.isfinite(r)):
        return 1e6
    return float(np.sum((r - np.array(list(targets.values()))) ** 2))


def build() -> dict:
    """The physiological joint description (SI)."""
    from mjjoint.resources import data_path
    from mjjoint.validation.report import segment_corridor

    paper = json.loads(data_path("c7t1_paper.json").read_text(encoding="utf-8"))
    joint = unit_conversion.joint_dict(paper, unit_conversion.SI)
    joint.pop("calibration", None)
    joint["slack"] = True
    joint["velocity"] = {"enabled": False, "scheme": "implicit", "form": "dissipative"}
    curves = load_ligament_curves()
    fits = {}
    for e in joint["elements"]:
        if e["name"] in LIGAMENTS:
            fit, tested = ligament_fit(e["name"], curves)
            e["constants"] = [*(round(float(a), 6) for a in fit.constants[:4]), 0.0]
            e["initial_force"] = LIGAMENT_PRELOAD_N
            e["tested_range"] = list(tested)
            fits[e["name"]] = {"r2": round(fit.r2, 4), "rms_N": round(fit.rms, 3), "samples": fit.n,
                               "active_bounds": fit.active_bounds,
                               "data": " + ".join(f"mattucci_{lig}" for lig in ELEMENT_DATA[e["name"]])}
    base = [e["constants"] for e in joint["elements"] if e["kind"] == "compression"]
    flexion = segment_corridor(load_segment_curves(), "flexion")
    targets = {float(m): float(v) for m, v in zip(flexion.at, flexion.mean, strict=True)}
    best = minimize_scalar(lambda q: disc_objective(joint, base, float(np.exp(q)), targets),
                           bounds=tuple(np.log(DISC_SCALE_BOUNDS)), method="bounded", options={"xatol": 1e-4})
    s = round(float(np.exp(best.x)), 5)
    joint = _with_disc_scale(joint, base, s)
    joint["description"] = ("Physiological C7-T1 joint: the paper's structure and reconstructed geometry "
                            "(MODEL.md §12) with ligament laws fitted to Mattucci's C7-T1 ligament data and the "
                            "disc calibrated on the Nightingale C7-T1 flexion segment data (docs/VALIDATION.md). "
                            "Generated by python -m mjjoint.tools.physiological; do not edit by hand.")
    joint["calibration"] = {
        "fitted_on": ["mattucci_anterior_longitudinal", "mattucci_posterior_longitudinal",
                      "mattucci_ligamentum_flavum", "mattucci_interspinous", "nightingale_c7t1_flexion"],
        "ligaments": fits,
        "ligament_method": (f"mjjoint.ligament.fit.fit_records (the code behind mjjoint fit), pooled over the C7-T1 "
                            f"specimens not left out of the source's average, each resampled at {RESAMPLE_POINTS} "
                            f"deflections spaced geometrically from {RESAMPLE_START_MM} mm to the end of the element "
                            "test's range; least squares subject to the element corridor (the specimens' range "
                            "every 0.25 mm, 0.5 % of its width kept clear: fit_records(within=ForceBounds)), which "
                            "is plain least squares where that stays inside (active_bounds 0); A5 not identifiable "
                            "from monotone quasi-static records, set to 0"),
        "disc_scale": s,
        "disc_method": ("A2..A4 of the paper's disc times disc_scale; least squares of the segment test's flexion "
                        "rotation (unilateral facets where the bilateral facet would pull) against the C7-T1 "
                        f"flexion specimens' mean at {list(targets)} N m "
                        f"({[round(v, 3) for v in targets.values()]} deg)"),
        "disc_residual_deg2": round(float(best.fun), 6),
        "predictions": ["nightingale_c7t1_extension", "every other data set"],
    }
    return joint


SCENE_HEADER = ("mjjoint scene of the physiological C7-T1 joint (docs/VALIDATION.md), SI units (N, m, s). Generated "
                f"by python -m mjjoint.tools.physiological from mjjoint/data/{JOINT_FILE}. qpos 0 = keyframe home "
                "= the neutral state under F23 = -50 N. Requires MuJoCo >= 4.0.1.")


def write_scene_asset(joint: dict, path: Path) -> None:
    """Write the scene of ``joint`` (home = the neutral state) to ``path``."""
    from mjjoint.scene.build import write_scene
    from mjjoint.validation.segment import neutral_loads

    write_scene(joint, str(path), neutral_loads(unit_conversion.SI), name="c7t1_physio", header=SCENE_HEADER)


def main() -> None:
    from mjjoint.output.files import write_text_atomic

    joint = build()
    path = Path(__file__).resolve().parents[1] / "data" / JOINT_FILE
    write_text_atomic(Path(path), json.dumps(joint, indent=1) + "\n")
    from mjjoint.validation.segment import segment_loads

    scene = Path(__file__).resolve().parents[2] / "assets" / SCENE_FILE
    write_scene_asset(joint, scene)
    print(f"wrote {path} and {scene} (disc_scale {joint['calibration']['disc_scale']})")
    for direction in ("flexion", "extension"):
        table, _ = segment_loads(unit_conversion.SI, direction, "neutral")
        lines = [f"# segment test, {direction} (mjjoint/validation/segment.py): 50 N axial compression held, "
                 "pure moment in 0.125 N m steps to 3.5 N m; row 0 = the neutral state", "# units: N-m-s",
                 "t,F13,F23,M3", *(",".join(f"{v:.12g}" for v in row) for row in table)]
        out = path.parent / f"loads_segment_{direction}.csv"
        write_text_atomic(out, "\n".join(lines) + "\n")
        print(f"wrote {out}")


if __name__ == "__main__":
    main()
