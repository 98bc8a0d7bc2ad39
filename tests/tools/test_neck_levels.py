"""The physiological per-level neck: its ligament file and its head-neck description rebuild from their data."""

from __future__ import annotations

import json

import mujoco
import numpy as np
import pytest

from mjjoint.resources import data_path, scene_path
from mjjoint.scene.anatomy import LIGAMENTS_FILE, level_names
from mjjoint.scene.chain import parse_chain
from mjjoint.scene.head_neck import build_head_neck_spec, parse_head
from mjjoint.tools.neck_levels import (
    DISC_MOMENTS_NM,
    DISCS_FILE,
    MIN_LEVEL_SPECIMENS,
    NO_SEGMENT_DATA_RULE,
    build_discs,
    build_head_neck,
    build_ligaments,
)
from mjjoint.tools.physiological import LIGAMENTS
from mjjoint.validation.data import load_ligament_curves
from mjjoint.validation.elements import ELEMENT_DATA, POOLED, data_curves
from mjjoint.validation.levels import data_set, subjects
from mjjoint.validation.segment import run_reference
from tests.same_meaning import assert_same_json

SHIPPED = json.loads(data_path(LIGAMENTS_FILE).read_text())
DISCS = json.loads(data_path(DISCS_FILE).read_text())


@pytest.mark.versions
def test_shipped_ligament_file_is_what_the_fits_give_and_says_it_is_calibration():
    assert_same_json(build_ligaments(), SHIPPED, LIGAMENTS_FILE)
    assert "CALIBRATION" in SHIPPED["description"] and "discs.json" in SHIPPED["disc"]["source"]


@pytest.mark.slow
@pytest.mark.versions
def test_shipped_disc_file_is_what_the_calibration_gives():
    assert_same_json(build_discs(), DISCS, DISCS_FILE)


def test_each_levels_disc_is_fitted_on_its_own_flexion_and_says_so():
    """The rule (discs.json): each level's factor by least squares on its own flexion means; C2-C3 (no segment data)
    takes C3-C4's. Checked from the shipped description, cut out as mjjoint segment-test does."""
    from mjjoint_reference import parse_joint

    _, found = subjects(scene_path("head_neck_physio.json"))
    for s in found:
        d = DISCS["levels"][s.level]
        if s.level in NO_SEGMENT_DATA_RULE:
            assert d["factor"] == DISCS["levels"][NO_SEGMENT_DATA_RULE[s.level]]["factor"] and "reason" in d
            assert data_set(s.level, "flexion") not in s.fitted_on
            continue
        assert d["fitted_on"] == s.level and data_set(s.level, "flexion") in s.fitted_on
        assert data_set(s.level, "extension") not in s.fitted_on  # extension: prediction
        run = run_reference(parse_joint(s.joint), "flexion")
        r = [run.rotation_at(m) for m in DISC_MOMENTS_NM]
        np.testing.assert_allclose(r, d["fitted_deg"], atol=6e-5)
        assert np.sum((np.array(r) - d["target_mean_deg"]) ** 2) == pytest.approx(d["residual_deg2"], abs=1e-3)


def test_c7t1_is_the_physiological_joint_and_each_level_fits_its_own_data_or_says_why_not():
    joint = {e["name"]: e for e in json.loads(data_path("c7t1_physiological.json").read_text())["elements"]}
    curves = load_ligament_curves()
    own = 0
    for level in level_names():
        for group in LIGAMENTS:
            entry = SHIPPED["levels"][level][group]
            n = len(data_curves(curves, ELEMENT_DATA[group], level))  # counted here, independently of the file
            assert entry["specimens_at_level"] == n
            if n >= MIN_LEVEL_SPECIMENS:
                assert entry["fitted_on_level"] == level and "reason" not in entry
                own += 1
            else:
                pooled = len(data_curves(curves, ELEMENT_DATA[group], POOLED))
                assert entry["fitted_on_level"] == POOLED and entry["specimens_fitted"] == pooled > n
                assert str(n) in entry["reason"] and "pooled" in entry["reason"]
    for group in LIGAMENTS:  # C7-T1 has its own data for every group: the physiological joint's laws (to the
        # last of the 6 decimals, where A4 ~ 1e9 shows the fit's 1e-15 rounding)
        assert SHIPPED["levels"]["C7-T1"][group]["constants"] == pytest.approx(joint[group]["constants"], rel=1e-14)
    assert own == 8  # C7-T1 (3 groups); C3-C4 ALL, PLL; C5-C6 ALL, PLL, posterior arch (2-3 specimens each)


@pytest.mark.versions
def test_shipped_physiological_head_neck_is_what_the_anatomy_gives_and_its_scene_rebuilds():
    shipped = json.loads(scene_path("head_neck_physio.json").read_text())
    assert_same_json(json.loads(json.dumps(build_head_neck())), shipped, "head_neck_physio.json")
    built = build_head_neck_spec(parse_chain(shipped), parse_head(shipped["head"])).compile()
    model = mujoco.MjModel.from_xml_path(str(scene_path("head_neck_physio.xml")))
    assert (built.nq, built.nv, built.nbody) == (model.nq, model.nv, model.nbody) == (23, 23, 15)  # C1 a body
    for field in ("body_mass", "body_ipos", "body_inertia", "body_pos", "dof_armature", "numeric_data", "tendon_user"):
        np.testing.assert_allclose(getattr(built, field), getattr(model, field), rtol=1e-12, atol=1e-15)


def test_the_physiological_neck_carries_each_levels_own_constants():
    desc = json.loads(scene_path("head_neck_physio.json").read_text())
    for level in desc["levels"]:
        for e in level["elements"]:
            if e["name"] in LIGAMENTS:
                assert e["constants"] == SHIPPED["levels"][level["name"]][e["name"]]["constants"]
    assert desc["head"]["mass_kg"] == pytest.approx(4.4955)
