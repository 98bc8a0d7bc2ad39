"""The two-joint upper neck's builder (mjjoint/tools/upper_neck.py): the shipped files rebuild from their data, the
calibration reproduces the O-C2 tests it was fitted on, and the record says which data are which."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mjjoint.model.inertials import CERVICAL
from mjjoint.resources import data_path
from mjjoint.scene.head_neck import TWO_JOINT_HEAD, parse_head
from mjjoint.tools.upper_neck import (
    CALIBRATION_FILE,
    KNOTS_NM,
    build_calibration,
    build_head,
    split_fractions,
    target_curves,
)
from tests.same_meaning import assert_same_json

HEAD = json.loads(data_path(TWO_JOINT_HEAD).read_text())
RECORD = json.loads(data_path(CALIBRATION_FILE).read_text())


def test_the_shipped_head_and_record_are_what_the_builder_gives():
    head = build_head()
    assert_same_json(head, HEAD, TWO_JOINT_HEAD)
    assert_same_json(build_calibration(head), RECORD, CALIBRATION_FILE)


def test_the_joints_in_series_reproduce_the_whole_o_c2_target_in_both_directions():
    neck = parse_head(HEAD).upper_neck
    for direction, sign in (("flexion", 1.0), ("extension", -1.0)):
        t = target_curves()[direction]
        # the rotation of each joint under the same moment M (the inverse of its law), summed: the serial O-C2 curve
        serial = []
        for m in t["moments"][1:]:
            total = 0.0
            for law in neck.laws:
                grid = np.radians(np.linspace(0.0, 40.0, 400001)) * sign
                total += float(np.interp(m, np.abs(law.moment(grid)), np.abs(grid)))
            serial.append(np.degrees(total))
        err = np.abs(np.array(serial) - t["mean_deg"][1:])
        assert err.max() < 0.34  # the straight lines between the knots: the record's residual
        knots = np.isin(np.round(t["moments"][1:], 6), KNOTS_NM)
        assert err[knots].max() < 2e-3  # at the knots the target itself (the file's 1e-4 deg rounding, inverted)
        assert RECORD["directions"][direction]["max_abs_residual_deg"] == pytest.approx(err.max(), abs=2e-3)


def test_the_split_is_panjabis_ratio_and_c1_is_ammrs():
    f = split_fractions()
    assert f == {"flexion": pytest.approx(3.5 / 15.0), "extension": pytest.approx(21.0 / 31.9)}
    neck = HEAD["upper_neck"]
    for direction in ("flexion", "extension"):
        c0c1 = np.array(neck["C0C1"][f"{direction}_deg_at_Nm"])[:, 1]
        c1c2 = np.array(neck["C1C2"][f"{direction}_deg_at_Nm"])[:, 1]
        np.testing.assert_allclose(c0c1 / (c0c1 + c1c2), f[direction], atol=1e-4)
    ammr = CERVICAL["C1"]
    assert neck["C1"]["mass_kg"] == pytest.approx(ammr.mass, rel=1e-12)
    assert neck["C1"]["inertia_kg_m2"] == list(ammr.inertia)


def test_the_record_names_calibration_and_prediction():
    assert "Nightingale" in RECORD["calibration"]["data"] and "Panjabi" in RECORD["split"]["data"]
    assert "impact" in RECORD["prediction"] and "CALIBRATED" in HEAD["note"]
    assert RECORD["directions"]["flexion"]["n"] == 12 and RECORD["directions"]["extension"]["n"] == 19
