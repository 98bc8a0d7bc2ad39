"""Build the two-joint upper neck: C0–C1 and C1–C2 with C1 a body (``mjjoint/data/neck/head_two_joints.json``).

**Calibration** (the only data fitted): the O–C2 flexibility tests of Nightingale et al. 2002 (female) and 2007
(male), ``upper_neck/c0c2_moment_rotation_full.csv``, over their whole range 0–3.5 N·m. The target of each direction
is the mean O–C2 rotation at every 0.1 N·m of the specimens whose records reach 3.5 N·m (:data:`TARGET_RULE`: a mean
over the same specimens at every moment, so the target is one set's curve, not a mix of sets that thins out as the
moment grows): 12 in flexion, 19 in extension.

**The split** between the two joints (:data:`SPLIT_RULE`): C0–C1 carries the fraction f of the O–C2 rotation at
every moment, C1–C2 the rest, f per direction the ratio of the joints' ranges of motion at 1.5 N·m of Panjabi et al.
(``upper_neck/c0c1_c1c2_rom_panjabi1988.csv``): flexion 3.5 / (3.5 + 11.5), extension 21.0 / (21.0 + 10.9). That the
ratio holds from 0 to 3.5 N·m is an assumption (Panjabi's tests end at 1.5 N·m).

**The laws**: each joint piecewise linear (``piecewise_linear``, docs/CHAIN.md §8) through its rotations at the
knots :data:`KNOTS_NM`; the two joints in series (the same moment through both, quasi-static) then give the target
exactly at the knots and the straight line between them (the residual at the other 0.1 N·m points is recorded).
Tested to 3.5 N·m each; beyond, the last slope, warned.

**C1's body** (parameters, not fitted): AMMR's C1 (``upper_neck/c1_ammr.json``): mass its share of the cervical mass
(as :data:`mjjoint.model.inertials.CERVICAL`), inertia, mass centre and the C0–C1 joint from the C1–C2 joint. The
head is the shipped one (``neck/head.json``), its mass centre from the condyles (the C0–C1 joint).

**Predictions**: each joint's own rotation (no per-joint data beyond Panjabi's one moment), every impact output.

``python -m mjjoint.tools.upper_neck`` writes the head file and ``upper_neck/two_joint_calibration.json`` (the
record: targets, knots, residuals, roles); ``tests/tools/test_upper_neck.py`` checks that the shipped files are what
this gives.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

import numpy as np

from mjjoint.model.inertials import CERVICAL_SPINE_MASS
from mjjoint.output.files import write_text_atomic
from mjjoint.resources import data_path
from mjjoint.scene.head_neck import TWO_JOINT_HEAD, TWO_JOINTS
from mjjoint.validation.data import load_segment_curves

__all__ = ["CALIBRATION_FILE", "KNOTS_NM", "SPLIT_RULE", "TARGET_RULE", "build_calibration", "build_head",
           "split_fractions", "target_curves"]

FULL_FILE = "neck/upper_neck/c0c2_moment_rotation_full.csv"
ROM_FILE = "neck/upper_neck/c0c1_c1c2_rom_panjabi1988.csv"
AMMR_FILE = "neck/upper_neck/c1_ammr.json"
CALIBRATION_FILE = "neck/upper_neck/two_joint_calibration.json"
TESTED_MOMENT_NM = 3.5
KNOTS_NM = (0.3, 0.6, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5)
"""Moments [N·m] of each joint's law points (8, the most a law holds): denser below 1 N·m, where the curve bends
most (the straight lines between them then miss the target by at most 0.33°, the record says where)."""
TARGET_RULE = ("per direction the mean O-C2 rotation, at every 0.1 N m from 0 to 3.5 N m, of the specimens of "
               "Nightingale et al. 2002 and 2007 whose records reach 3.5 N m")
SPLIT_RULE = ("C0-C1 takes the fraction f of the O-C2 rotation at every moment, C1-C2 the rest; f per direction the "
              "ratio of the two joints' ranges of motion at 1.5 N m of Panjabi et al. 1988, held over 0-3.5 N m "
              "(an assumption)")
DIRECTIONS = ("flexion", "extension")
ROUND_DEG = 4


def target_curves() -> dict[str, dict[str, Any]]:
    """Per direction: the moments [N·m], the target mean O–C2 rotation [deg] (:data:`TARGET_RULE`), its specimens
    (study and specimen) and the mean of the other specimens at 1 and 2 N·m (a check on the same studies)."""
    curves = [c for c in load_segment_curves(data_path(FULL_FILE)) if c.level == "C0C2"]
    out = {}
    for direction in DIRECTIONS:
        mine = [c for c in curves if c.direction == direction]
        full = [c for c in mine if c.moment[-1] >= TESTED_MOMENT_NM - 1e-9]
        moments = full[0].moment
        mean = np.mean([c.rotation for c in full], axis=0)
        rest = [c for c in mine if c not in full]
        out[direction] = {
            "moments": moments, "mean_deg": mean,
            "specimens": [f"{c.study} {c.specimen}" for c in full],
            "others_mean_deg_at_1_2_Nm": [float(np.mean([np.interp(m, c.moment, c.rotation) for c in rest
                                                         if c.moment[-1] >= m - 1e-9])) for m in (1.0, 2.0)],
            "others": len(rest)}
    return out


def split_fractions() -> dict[str, float]:
    """f per direction (:data:`SPLIT_RULE`) from the Panjabi table."""
    with data_path(ROM_FILE).open(encoding="utf-8") as fh:
        rows = list(csv.DictReader(line for line in fh if not line.startswith("#")))
    rom = {(r["joint"], r["direction"]): float(r["rom_deg"]) for r in rows}
    return {d: rom[("C0C1", d)] / (rom[("C0C1", d)] + rom[("C1C2", d)]) for d in DIRECTIONS}


def _ammr_c1() -> dict[str, Any]:
    """C1's mass properties and the C0–C1 joint's place (the description's ``upper_neck.C1`` and ``c0c1_m``)."""
    a = json.loads(data_path(AMMR_FILE).read_text(encoding="utf-8"))
    below = a["C2C1JntNode_pos_m"]
    jxx, jyy, jzz = a["Jii_kg_m2"]  # AMMR x anterior, y superior, z lateral -> MuJoCo X, Y (lateral), Z
    return {"C1": {"mass_kg": round(a["mass_share"] * CERVICAL_SPINE_MASS, 10), "inertia_kg_m2": [jxx, jzz, jyy],
                   "com_m": [round(a["sCoM_pos_m"][k] - below[k], 6) for k in range(2)]},
            "c0c1_m": [round(a["C1C0JntNode_pos_m"][k] - below[k], 6) for k in range(2)]}


def _law(rotations: np.ndarray) -> dict[str, list[list[float]]]:
    return [[m, round(float(r), ROUND_DEG)] for m, r in zip(KNOTS_NM, rotations, strict=True)]


def build_head() -> dict[str, Any]:
    """The shipped head with the calibrated two-joint upper neck (an ``eddy-head/1`` object, module docstring)."""
    head = json.loads(data_path("neck/head.json").read_text(encoding="utf-8"))
    targets, f = target_curves(), split_fractions()
    laws: dict[str, dict[str, Any]] = {j: {"model": "piecewise_linear"} for j in ("C0C1", "C1C2")}
    for d in DIRECTIONS:
        at_knots = np.interp(KNOTS_NM, targets[d]["moments"], targets[d]["mean_deg"])
        laws["C0C1"][f"{d}_deg_at_Nm"] = _law(f[d] * at_knots)
        laws["C1C2"][f"{d}_deg_at_Nm"] = _law((1.0 - f[d]) * at_knots)
    for law in laws.values():
        law.update(tested_moment_Nm=TESTED_MOMENT_NM, damping_Nms_per_rad=0.0)
    return {"schema": head["schema"],
            "note": ("Head (mjjoint/data/neck/head.json, its mass centre from the condyles: the C0-C1 joint) and a "
                     "two-joint upper neck, SI: C1 a body (AMMR), C0-C1 and C1-C2 laws CALIBRATED on the O-C2 tests "
                     "of Nightingale et al. 2002/2007 over 0-3.5 N m, split by Panjabi et al. 1988's ROM ratio; "
                     "generated by python -m mjjoint.tools.upper_neck, sources in neck/upper_neck/README.md"),
            **{k: head[k] for k in ("mass_kg", "inertia_kg_m2", "com_m")},
            "upper_neck": {"model": TWO_JOINTS, **_ammr_c1(), **laws}}


def _serial(head: dict[str, Any], direction: str, moments: np.ndarray) -> np.ndarray:
    """O–C2 rotation [deg] of the two joints in series at ``moments`` (the same moment through both)."""
    total = np.zeros_like(moments)
    for joint in ("C0C1", "C1C2"):
        pts = np.array(head["upper_neck"][joint][f"{direction}_deg_at_Nm"])
        m, r = np.concatenate([[0.0], pts[:, 0]]), np.concatenate([[0.0], pts[:, 1]])
        total += np.interp(moments, m, r)
    return total


def build_calibration(head: dict[str, Any] | None = None) -> dict[str, Any]:
    """The calibration record: per direction the target, the serial response of the laws, the residuals; the
    rules; which data are calibration and which prediction."""
    head = head if head is not None else build_head()
    targets, f = target_curves(), split_fractions()
    directions = {}
    for d in DIRECTIONS:
        t = targets[d]
        serial = _serial(head, d, t["moments"])
        res = serial - t["mean_deg"]
        directions[d] = {
            "specimens": t["specimens"], "n": len(t["specimens"]), "c0c1_fraction": round(f[d], 6),
            "moments_Nm": [round(float(m), 3) for m in t["moments"]],
            "target_mean_deg": [round(float(v), ROUND_DEG) for v in t["mean_deg"]],
            "serial_deg": [round(float(v), ROUND_DEG) for v in serial],
            "max_abs_residual_deg": round(float(np.max(np.abs(res))), ROUND_DEG),
            "rms_residual_deg": round(float(np.sqrt(np.mean(res ** 2))), ROUND_DEG),
            "check_other_specimens": {
                "role": "check on the same studies (not independent proof): the specimens whose records stop "
                        "below 3.5 N m",
                "n": t["others"], "mean_deg_at_1_2_Nm": [round(v, ROUND_DEG) for v in t["others_mean_deg_at_1_2_Nm"]],
                "model_deg_at_1_2_Nm": [round(float(v), ROUND_DEG) for v in _serial(head, d, np.array([1.0, 2.0]))]}}
    return {
        "schema": "mjjoint-upper-neck-calibration/1",
        "description": ("Calibration record of the two-joint upper neck in mjjoint/data/neck/head_two_joints.json; "
                        "generated by python -m mjjoint.tools.upper_neck; do not edit by hand."),
        "calibration": {"data": "Nightingale et al. 2002/2007 O-C2 flexibility tests (c0c2_moment_rotation_full.csv)",
                        "target_rule": TARGET_RULE, "knots_Nm": list(KNOTS_NM)},
        "split": {"data": "Panjabi et al. 1988 C0-C1 and C1-C2 ROM at 1.5 N m (c0c1_c1c2_rom_panjabi1988.csv)",
                  "rule": SPLIT_RULE},
        "parameters": "C1's mass properties and the C0-C1 joint's place: AMMR (c1_ammr.json), not fitted",
        "prediction": ("each joint's own rotation at every moment (no per-joint data beyond Panjabi's 1.5 N m), "
                       "beyond 3.5 N m everything (extrapolated, warned), and every impact output"),
        "directions": directions,
    }


def main() -> None:
    root = Path(__file__).resolve().parents[1] / "data"
    head = build_head()
    write_text_atomic(root / TWO_JOINT_HEAD, json.dumps(head, indent=1) + "\n")
    write_text_atomic(root / CALIBRATION_FILE, json.dumps(build_calibration(head), indent=1) + "\n")
    print(f"wrote {root / TWO_JOINT_HEAD} and {root / CALIBRATION_FILE}")


if __name__ == "__main__":
    main()
