"""Per-level ligament constants of the physiological neck (``mjjoint/data/neck/anatomy/ligaments.json``) and the
head–neck description built on them (``assets/head_neck_physio.json``).

**Calibration on element data, not validation.** Each ligament group of each level C2–C3 … C7–T1 is fitted by the
physiological joint's method (:func:`mjjoint.tools.physiological.ligament_fit`: the code behind ``mjjoint
fit``, pooled over the level's Mattucci quasi-static specimens not left out of the source's average, geometric
resampling, least squares within the element corridor where the level has :data:`~mjjoint.validation.elements.
MIN_SPECIMENS` specimens for one) where the level has at least :data:`MIN_LEVEL_SPECIMENS` specimens; otherwise
the level takes the C7–T1 set, and the file says so with the reason. One specimen is one donor's curve, not a
level's: it is not fitted. The discs keep the physiological joint's constants, whose factor was calibrated on
C7–T1 flexion only (docs/VALIDATION.md §5); at the other levels that is an assumption, stated in the file.

``python -m mjjoint.tools.neck_levels`` rewrites the ligament file and ``assets/head_neck_physio.json``; then
``mjjoint chain assets/head_neck_physio.json --out assets/head_neck_physio.xml`` builds the scene (docs/CHAIN.md
§9).
Tests: ``tests/tools/test_neck_levels.py``.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mjjoint import units as unit_conversion
from mjjoint.ligament.fit import IdentifiabilityWarning, LawFit, fit_records
from mjjoint.output.files import write_text_atomic
from mjjoint.resources import data_path
from mjjoint.scene.anatomy import ANATOMY_FILE, LIGAMENTS_FILE, anatomical_chain, carried_home, level_names
from mjjoint.scene.head_neck import TWO_JOINT_HEAD, head_neck_description
from mjjoint.tools.physiological import JOINT_FILE, LIGAMENTS, ligament_fit, ligament_records
from mjjoint.units import STANDARD_GRAVITY
from mjjoint.validation.data import load_ligament_curves, load_segment_curves
from mjjoint.validation.elements import ELEMENT_DATA, POOLED, SIDES, data_curves
from mjjoint.validation.failure_laws import LAWS_FILE
from mjjoint.validation.levels import STEP_NM, data_set, level_joint, specimen_corridor
from mjjoint.validation.segment import moment_grid, run_reference
from mjjoint_reference.law.ligament_law import JOINT_KEYS

MIN_LEVEL_SPECIMENS = 2
SCHEMA = "mjjoint-neck-ligaments/1"
DISCS_FILE = "neck/anatomy/discs.json"
DISCS_SCHEMA = "mjjoint-neck-discs/1"
DISC_MOMENTS_NM = (1.5, 2.0, 3.5)
"""The flexion moments each level's disc is calibrated at (the moments its segment points are judged at)."""
DISC_FACTOR_BOUNDS = (0.1, 10.0)
NO_SEGMENT_DATA_RULE = {"C2-C3": "C3-C4"}
"""A level without segment data takes the disc factor of the named adjacent level."""
CAPSULE, CAPSULE_ID = "capsular_ligaments", 9
"""The capsular-ligament element of each level (id 8 is the interspinous element of the split posterior arch,
:mod:`mjjoint.tools.neck_failure`)."""
GROUPS = (*LIGAMENTS, CAPSULE)
"""The ligament groups of each level in the ligament file."""
THROUGH_FAILURE = {"posterior_longitudinal_ligament": "posterior_longitudinal"}
"""The groups of every level on their fitted laws through failure (MODEL.md §18, :data:`~mjjoint.law.failure.
LAWS_FILE`: element name -> the laws' ligament name), axial by their own ``element_model``: the
P.L.L., whose Eq 2.1 shear component ended the NBDL horizons at the end of its law's rising branch
(docs/CHAIN.md §9). The other groups stay on Eq 2.1 (in the axial model the levels cannot carry their segment
calibration, docs/CHAIN.md §9)."""
CAPSULE_SPAN_M = 2e-3
"""Distance [m] between a capsule element's two attachment points, centred on the facet joint along the facet's
normal: a choice of this project. The component law reads the points' displacements, not their distance: the span
sets the line's direction (the signs σ, MODEL.md §5a, and the split of its preload) and the drawn tendon only."""


def _level_fit(name: str, curves, source: str) -> tuple[LawFit, tuple[float, float], bool]:
    """The group's corridor-bounded fit (:func:`ligament_fit`) and its data range; where that law leaves its rising
    branch inside the range (a cubic cannot follow a curve that flattens: the capsules), the same fit with its
    slope also held ≥ 0 on the corridor's deflections (``ForceBounds.rising``); the flag says which."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IdentifiabilityWarning)  # A5 = 0, as the physiological joint
        fit, tested = ligament_fit(name, curves, source)
        if fit.branch is not None and fit.branch.hi >= tested[1]:
            return fit, tested, False
        records, bounds, top = ligament_records(name, curves, source)
        if bounds is None:
            raise ValueError(f"{name} at {source}: its fit leaves its rising branch at "
                             f"{fit.branch.hi if fit.branch else 0.0:.6g} m inside its data, and no corridor")
        report = fit_records(records, units=unit_conversion.SI, within=dataclasses.replace(bounds, rising=True))
    return report.pooled, (0.0, top), True


def _group(name: str, level: str, curves) -> dict[str, Any]:
    n = len(data_curves(curves, ELEMENT_DATA[name], level))
    source = level if n >= MIN_LEVEL_SPECIMENS else POOLED
    fit, tested, rising = _level_fit(name, curves, source)
    sides = SIDES.get(name, 1)
    out: dict[str, Any] = {
        "constants": [*(round(float(a) * sides, 6) for a in fit.constants[:4]), 0.0],
        "tested_range": [round(v, 9) for v in tested],
        "fitted_on_level": source,
        "specimens_at_level": n,
        "specimens_fitted": len(data_curves(curves, ELEMENT_DATA[name], source)),
        "r2": round(fit.r2, 4), "rms_N": round(fit.rms, 3), "active_bounds": fit.active_bounds,
        "data": " + ".join(f"mattucci_{lig}" for lig in ELEMENT_DATA[name]),
    }
    if rising:
        out["rising_held"] = ("the corridor-bounded least squares leaves its rising branch inside the data's range: "
                              "fitted with its slope also held >= 0 at the corridor's deflections")
    if sides != 1:
        out["sides"] = sides
        out["constants_per_side"] = [*(round(float(a), 6) for a in fit.constants[:4]), 0.0]
        out["sides_note"] = (f"the sagittal element stands for the left and the right ligament: its constants are "
                             f"{sides} x one side's (the fit on the tested ligaments, each one side)")
    if source != level:
        out["reason"] = (f"{n} specimen(s) of this group at {level} (fewer than {MIN_LEVEL_SPECIMENS}): fitted on "
                         "the pooled curves of every level (each specimen and level one curve)")
    return out


def build_ligaments(curves=None) -> dict[str, Any]:
    """The ligament file's content (module docstring)."""
    curves = curves if curves is not None else load_ligament_curves()
    levels = {name: {g: _group(g, name, curves) for g in GROUPS} for name in level_names()}
    return {
        "schema": SCHEMA,
        "description": ("Per-level Eq 2.1 constants (SI: N, m) of the physiological neck's ligament groups: "
                        "Eddy's three (the posterior-arch group fitted on flavum + interspinous, no capsules) and "
                        "the capsular ligaments, an element of their own (both sides in one sagittal element). "
                        "CALIBRATION on element data (Mattucci quasi-static ligament tests, "
                        "mjjoint/data/validation/mattucci_ligaments/), never proof. Generated by python -m "
                        "mjjoint.tools.neck_levels; do not edit by hand."),
        "method": (f"mjjoint.tools.physiological.ligament_fit per level (the physiological joint's method, "
                   f"docs/VALIDATION.md §5; the element corridor bounds the fit where the data have 3 specimens); "
                   f"a level with fewer than {MIN_LEVEL_SPECIMENS} specimens of a group is fitted on the pooled "
                   "curves of every level"),
        "disc": {"source": DISCS_FILE,
                 "note": ("each level's disc is calibrated on that level's flexion segment data (discs.json); the "
                          "ligament constants here are element data only")},
        "levels": levels,
    }


def _read(name: str) -> Any:
    return json.loads(data_path(name).read_text(encoding="utf-8"))


def scaled_discs(chain_obj: Mapping[str, Any], factors: Mapping[str, float]) -> dict[str, Any]:
    """A copy of the chain whose level ``name``'s disc elements have A2..A4 times ``factors[name]`` (A1 kept, as the
    physiological joint's ``disc_scale``); levels not in ``factors`` keep theirs."""
    out = copy.deepcopy(dict(chain_obj))
    for level in out["levels"]:
        f = factors.get(level["name"])
        if f is None:
            continue
        for e in level["elements"]:
            if e["kind"] == "compression":
                a = e["constants"]
                e["constants"] = [a[0], a[1] * f, a[2] * f, a[3] * f, a[4]]
    return out


def failure_law(laws: Mapping[str, Any], ligament: str, level: str) -> dict[str, Any]:
    """The ``law`` object (MODEL.md §11, SI) of ``ligament`` at ``level`` from the laws file's ``laws``: the level's
    own fit, else the pooled one."""
    table = laws[ligament]
    entry = table.get(level) or next(v for v in table.values() if v["fitted_on"] == POOLED)
    return {"kind": "ligament_failure", **{key: entry[field] for field, key in JOINT_KEYS.items()}}


def on_failure_law(element: dict[str, Any], law: Mapping[str, Any]) -> None:
    """Put ``element`` (in place) on the law through failure ``law``, axial; its Eq 2.1 constants and tested range
    go (the law carries its own regions)."""
    element.pop("constants", None)
    element.pop("tested_range", None)
    element.update(law=dict(law), element_model="axial")


def with_failure_laws(chain_obj: Mapping[str, Any], laws: Mapping[str, Any]) -> dict[str, Any]:
    """A copy of the chain whose :data:`THROUGH_FAILURE` groups are on their fitted laws (preloads kept); each
    level's ``calibration.ligaments`` then names the level the law was fitted on."""
    out = copy.deepcopy(dict(chain_obj))
    for level in out["levels"]:
        for e in level["elements"]:
            ligament = THROUGH_FAILURE.get(e["name"])
            if ligament is None:
                continue
            on_failure_law(e, failure_law(laws, ligament, level["name"]))
            own = laws[ligament].get(level["name"], {}).get("fitted_on") == "level"
            fitted_on = level["name"] if own else POOLED
            level["calibration"]["ligaments"][e["name"]] = fitted_on
            level["calibration"].setdefault("through_failure", {})[e["name"]] = (
                f"law through failure (mjjoint/data/{LAWS_FILE}, {ligament}), fitted on {fitted_on}: Mattucci's full "
                "curves")
    return out


def _with_calibration(chain_obj: dict[str, Any], ligaments: Mapping[str, Any],
                      discs: Mapping[str, Any] | None) -> dict[str, Any]:
    """Each level's ``calibration`` (informational: ``fitted_on``, the data sets its constants were fitted on)."""
    for level in chain_obj["levels"]:
        name = level["name"]
        fitted = sorted({f"mattucci_{lig}" for g in GROUPS for lig in ELEMENT_DATA[g]})
        cal: dict[str, Any] = {"ligaments": {g: ligaments["levels"][name][g]["fitted_on_level"] for g in GROUPS}}
        if discs is not None:
            d = discs["levels"][name]
            cal["disc_factor"] = d["factor"]
            cal["disc_fitted_on"] = d["fitted_on"]
            if d["fitted_on"] == name:
                fitted.append(data_set(name, "flexion"))
        level["calibration"] = {"fitted_on": fitted, **cal, **level.get("calibration", {})}
    return chain_obj


def _landmark(p: Sequence[float]) -> complex:
    """A landmark (anterior, superior) [mm] of levels.json as a point (x posterior, y superior) [m], as a complex."""
    return complex(-p[0], p[1]) * 1e-3


def _placed(src: tuple[complex, complex], dst: tuple[complex, complex], p: complex) -> complex:
    """``p`` carried by the similarity (turn, scale, shift) that takes the points ``src`` onto ``dst``."""
    a = (dst[1] - dst[0]) / (src[1] - src[0])
    return a * (p - src[0]) + dst[0]


def capsule_geometry(chain_obj: Mapping[str, Any], k: int, anatomy: Mapping[str, Any]) -> dict[str, Any]:
    """Level ``k``'s capsule element line (docs/CHAIN.md §9), in the level's frames [m].

    Each vertebra's landmark frame (levels.json, ``landmarks_sagittal_mm``) is placed on the level by the similarity
    that takes its midline A.L.L. and P.L.L. attachment points (``ligament_attachments_sagittal_mm``) onto the
    level's A.L.L. and P.L.L. element points: the inferior vertebra's in the T1 frame, the superior vertebra's in
    the T1 frame at the section 5.1 home. The joint centre is the mean of the inferior vertebra's superior facet
    centre and the superior vertebra's inferior facet centre (``facet_centre_sagittal_mm``) so placed. The line is
    the level's own facet normal at the home contact (the facet curves of the level, turned by its published facet
    angle), :data:`CAPSULE_SPAN_M` long, centred on the joint centre; its C7 point re-expressed in the C7 facet
    frame. The landmark set's own facet planes are not used (its two facets of one joint disagree by up to 25°)."""
    from mjjoint_reference import parse_joint
    from mjjoint_reference.joint.joint import frame_matrix

    level = chain_obj["levels"][k]
    entry = next(lv for lv in anatomy["levels"] if lv["name"] == level["name"])
    inferior, superior = (anatomy["vertebrae"][entry[v]] for v in ("inferior", "superior"))
    att = entry["ligament_attachments_sagittal_mm"]
    j = parse_joint(level_joint(chain_obj, k))
    y1, slope1, _ = j.t1_facet.derivatives(j.x23_0)
    y2 = j.c7_facet.derivatives(j.x32_0)[0]
    a, m = frame_matrix(j.alpha, 0.0, "exact"), frame_matrix(j.alpha, j.gamma_0, j.trig)
    o3 = np.asarray(j.t1_facet_origin) + a @ np.array([j.x23_0, y1]) - m @ np.array([j.x32_0, y2])
    el = {e.name: e for e in j.elements}
    lines = ("anterior_longitudinal_ligament", "posterior_longitudinal_ligament")
    on_t1 = tuple(complex(*el[n].t1_point) for n in lines)
    on_c7 = tuple(complex(*(o3 + m @ np.asarray(el[n].c7_point))) for n in lines)
    lower = _placed((_landmark(att["all"][0]), _landmark(att["pll"][0])), on_t1, _landmark(np.add(
        inferior["landmarks_sagittal_mm"]["posterior_superior_vertebral_body"],
        inferior["facet_centre_sagittal_mm"]["superior"])))
    upper = _placed((_landmark(att["all"][1]), _landmark(att["pll"][1])), on_c7, _landmark(
        superior["facet_centre_sagittal_mm"]["inferior"]))  # from its frame's origin, the posterior-inferior corner
    centre = np.array([(lower + upper).real, (lower + upper).imag]) / 2.0
    tangent = a @ np.array([1.0, slope1])
    tangent = tangent / np.hypot(*tangent)
    tangent = tangent if tangent[0] < 0.0 else -tangent  # up the facet plane, towards anterior (x2 < 0)
    t1_point = centre - 0.5 * CAPSULE_SPAN_M * tangent
    c7_point = np.linalg.solve(m, centre + 0.5 * CAPSULE_SPAN_M * tangent - o3)
    return {"t1_point": [float(v) for v in t1_point], "c7_point": [float(v) for v in c7_point],
            "joint_centre_t1_frame_m": [round(float(v), 9) for v in centre],
            "facet_tangent_t1_frame": [round(float(v), 9) for v in tangent],
            "landmark_facet_gap_m": round(abs(upper - lower), 9)}


def with_capsules(chain_obj: Mapping[str, Any], anatomy: Mapping[str, Any],
                  ligaments: Mapping[str, Any]) -> dict[str, Any]:
    """A copy of the chain with each level's capsule element (:data:`CAPSULE`, id :data:`CAPSULE_ID`) on the line of
    :func:`capsule_geometry`, its constants those of the ligament file (both sides), 1 N at its neutral state as
    the level's other ligaments; each level's ``calibration.capsule_geometry`` records where the line comes from."""
    out = copy.deepcopy(dict(chain_obj))
    for k, level in enumerate(out["levels"]):
        g = capsule_geometry(chain_obj, k, anatomy)
        c = ligaments["levels"][level["name"]][CAPSULE]
        level["elements"].append({"id": CAPSULE_ID, "name": CAPSULE, "kind": "tension", "t1_point": g.pop("t1_point"),
                                  "c7_point": g.pop("c7_point"), "constants": list(c["constants"]),
                                  "initial_force": 1.0, "tested_range": list(c["tested_range"])})
        level.setdefault("calibration", {})["capsule_geometry"] = {
            **g, "source": ("mjjoint/data/neck/anatomy/levels.json: the landmarks, facet centres and midline "
                            "A.L.L./P.L.L. attachments of both vertebrae (cspinemodel), placed on the level by "
                            "mjjoint.tools.neck_levels.capsule_geometry; the normal is the level's facet curve's")}
    return out


def _neck_chain(factors: Mapping[str, float] | None = None, capsules: bool = True) -> dict[str, Any]:
    anatomy, ligaments = _read(ANATOMY_FILE), _read(LIGAMENTS_FILE)
    chain = anatomical_chain(_read(JOINT_FILE), anatomy, ligaments, description=NECK_DESCRIPTION)
    if capsules:
        chain = with_capsules(chain, anatomy, ligaments)
    return scaled_discs(chain, factors or {})


def build_head_neck(discs: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The physiological head–neck description: the per-level neck (each level's disc times its factor of the disc
    file, ``discs``; default the shipped one) and the shipped head on its calibrated two-joint upper neck
    (:data:`mjjoint.scene.head_neck.TWO_JOINT_HEAD`, :mod:`mjjoint.tools.upper_neck`)."""
    discs = discs if discs is not None else _read(DISCS_FILE)
    factors = {name: d["factor"] for name, d in discs["levels"].items()}
    head = _read(TWO_JOINT_HEAD)
    chain = _with_calibration(_neck_chain(factors), _read(LIGAMENTS_FILE), discs)
    # the levels as on the lumped hinge: each posterior disc at its neutral force under the head's weight alone (C1's
    # weight and the moments are the static arch's, mjjoint.scene.anatomy.carried_home), so the lower neck and its
    # disc calibration do not change with the upper neck
    home = carried_home(chain, head["mass_kg"] * STANDARD_GRAVITY)
    return head_neck_description(with_failure_laws(home, _read(LAWS_FILE)["laws"]), head, HEAD_SOURCE)


def _level_flexion(desc: Mapping[str, Any], k: int, factor: float, moments) -> np.ndarray:
    """Level ``k``'s flexion rotations [deg] at ``moments`` in the segment test, its disc times ``factor``."""
    from mjjoint_reference import parse_joint

    joint = level_joint({key: v for key, v in desc.items() if key != "head"}, k)
    for e in joint["elements"]:
        if e["kind"] == "compression":
            a = e["constants"]
            e["constants"] = [a[0], a[1] * factor, a[2] * factor, a[3] * factor, a[4]]
    run = run_reference(parse_joint(joint), "flexion", moments=moment_grid(tuple(moments), STEP_NM))
    return np.array([run.rotation_at(m) for m in moments])


def build_discs(progress=None) -> dict[str, Any]:
    """The disc file: per level one factor on the physiological joint's disc A2..A4, by least squares of the level's
    segment-test flexion rotations (the level cut out of the head–neck description, as ``mjjoint segment-test``
    runs it) against the mean of that level's flexion specimens at :data:`DISC_MOMENTS_NM`; a level without
    segment data takes the factor of its neighbour (:data:`NO_SEGMENT_DATA_RULE`). Extension is not used."""
    from scipy.optimize import minimize_scalar

    from mjjoint_reference import InputError as ReferenceInputError

    curves = load_segment_curves()
    desc = build_head_neck({"levels": {n: {"factor": 1.0, "fitted_on": None} for n in level_names()}})
    names = [lv["name"] for lv in desc["levels"]]
    levels: dict[str, Any] = {}
    for k, name in enumerate(names):
        if name in NO_SEGMENT_DATA_RULE:
            continue
        c = specimen_corridor(curves, name, "flexion", DISC_MOMENTS_NM)
        targets = np.array(c.mean) if c is not None else np.array([np.nan])
        if not np.all(np.isfinite(targets)):
            raise ValueError(f"{name}: no flexion corridor at {DISC_MOMENTS_NM} N m")

        def misfit(q: float, k=k, targets=targets) -> float:
            try:
                r = _level_flexion(desc, k, float(np.exp(q)), DISC_MOMENTS_NM)
            except ReferenceInputError:  # a disc too soft to carry its initial force on its law's rising branch
                return 1e6
            return float(np.sum((r - targets) ** 2)) if np.all(np.isfinite(r)) else 1e6

        best = minimize_scalar(misfit, bounds=tuple(np.log(DISC_FACTOR_BOUNDS)), method="bounded",
                               options={"xatol": 1e-5})
        f = round(float(np.exp(best.x)), 5)
        r = _level_flexion(desc, k, f, DISC_MOMENTS_NM)
        levels[name] = {"factor": f, "fitted_on": name, "data": data_set(name, "flexion"),
                        "specimens": [int(v) for v in c.n], "target_mean_deg": [round(float(v), 4) for v in targets],
                        "fitted_deg": [round(float(v), 4) for v in r],
                        "residual_deg2": round(float(np.sum((r - targets) ** 2)), 6)}
        if progress:
            progress(name, f)
    for name, neighbour in NO_SEGMENT_DATA_RULE.items():
        levels[name] = {"factor": levels[neighbour]["factor"], "fitted_on": neighbour,
                        "reason": f"no segment data at {name} in the package: the factor of {neighbour}"}
    return {
        "schema": DISCS_SCHEMA,
        "description": ("Per-level disc factor of the physiological neck: A2..A4 of the physiological C7-T1 joint's "
                        "disc (mjjoint/data/c7t1_physiological.json) times factor. CALIBRATION on each level's "
                        "FLEXION segment data (Nightingale, mjjoint/data/validation/nightingale_segment/); every "
                        "extension rotation is a prediction. Generated by python -m mjjoint.tools.neck_levels; "
                        "do not edit by hand."),
        "rule": (f"each level's disc calibrated on that level's flexion (least squares of the segment-test "
                 f"rotation, mjjoint segment-test's protocol: 50 N preload, the level cut out of "
                 f"assets/{NECK_SCENE}, bilateral facets, against the specimens' mean at {list(DISC_MOMENTS_NM)} N m), "
                 "extension predicted; a level without segment data takes its neighbour's factor"),
        "moments_Nm": list(DISC_MOMENTS_NM),
        "levels": {name: levels[name] for name in names},
    }


HEAD_SOURCE = ("head, C1 and the two-joint upper neck (C0-C1, C1-C2) from mjjoint/data/neck/head_two_joints.json, "
               "built by python -m mjjoint.tools.upper_neck")
"""What the physiological neck's description says of its head."""
NECK_SCENE, NECK_XML = "head_neck_physio.json", "head_neck_physio.xml"
"""The physiological neck's description and scene in ``assets/``, beside the shipped ``head_neck.*`` (the paper's
stacked chain): docs/CHAIN.md §9 says why it is not the default."""
NECK_DESCRIPTION = (
    "Physiological per-level neck C2-T1 (six levels), generated by python -m mjjoint.tools.neck_levels "
    "(mjjoint.scene.anatomy.anatomical_chain) from the physiological C7-T1 joint "
    "(mjjoint/data/c7t1_physiological.json), "
    "the per-level anatomy mjjoint/data/neck/anatomy/levels.json (every number with its source or marked scaled) and "
    "the per-level ligament constants mjjoint/data/neck/anatomy/ligaments.json (calibration on Mattucci element "
    "data; pooled over every level where a level has fewer than 2 specimens). Level k: the C7-T1 level scaled by its "
    "end-plate depth ratio, facets turned by the published facet-angle difference; discs: each level's own factor "
    "(mjjoint/data/neck/anatomy/discs.json), calibrated on that level's flexion segment data (C2-C3: C3-C4's), "
    "extension predicted; each level's calibration names what it was fitted on. The P.L.L. of every level on its "
    "law through failure (mjjoint/data/validation/mattucci_ligaments/failure_laws.json, fitted on Mattucci's full "
    "curves; pooled where the level has no fit), axial; the other groups Eq 2.1. Parallel level frames "
    "(no lordosis), docs/CHAIN.md sections 6 and 9. Home: each posterior disc "
    "held at its neutral force under the head's weight, the posterior-arch group static, so that the section 5.1 "
    "state carries the head's weight and moment (mjjoint.scene.anatomy.carried_home)."
)


def main() -> None:
    root = Path(__file__).resolve().parents[1]
    path = root / "data" / "neck" / "anatomy" / "ligaments.json"
    write_text_atomic(path, json.dumps(build_ligaments(), indent=1) + "\n")
    print(f"wrote {path}")
    discs = build_discs(progress=lambda name, f: print(f"  disc {name}: factor {f}"))
    write_text_atomic(root / "data" / DISCS_FILE, json.dumps(discs, indent=1) + "\n")
    print(f"wrote {root / 'data' / DISCS_FILE}")
    assets = root.parent / "assets"
    write_text_atomic(assets / NECK_SCENE, json.dumps(build_head_neck(), indent=1) + "\n")
    print(f"wrote {assets / NECK_SCENE}; now: mjjoint chain assets/{NECK_SCENE} --out assets/{NECK_XML}")


if __name__ == "__main__":
    main()
