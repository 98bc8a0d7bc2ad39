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
from mjjoint.validation.data import load_ligament_curves
from mjjoint.validation.elements import ELEMENT_DATA, data_curves
from mjjoint.validation.neck_levels import MIN_LEVEL_SPECIMENS, build_head_neck, build_ligaments
from mjjoint.validation.physiological import LIGAMENTS
from tests.same_meaning import assert_same_json

SHIPPED = json.loads(data_path(LIGAMENTS_FILE).read_text())


@pytest.mark.versions
def test_shipped_ligament_file_is_what_the_fits_give_and_says_it_is_calibration():
    assert_same_json(build_ligaments(), SHIPPED, LIGAMENTS_FILE)
    assert "CALIBRATION" in SHIPPED["description"] and "C7-T1 flexion" in SHIPPED["disc"]["note"]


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
                assert entry["fitted_on_level"] == "C7-T1" and entry["constants"] == SHIPPED["levels"]["C7-T1"][group][
                    "constants"] and str(n) in entry["reason"]
        for group in LIGAMENTS:
            if SHIPPED["levels"][level][group]["fitted_on_level"] == "C7-T1":
                assert SHIPPED["levels"][level][group]["constants"] == joint[group]["constants"]
    assert own == 8  # C7-T1 (3 groups); C3-C4 ALL, PLL; C5-C6 ALL, PLL, posterior arch (2-3 specimens each)


@pytest.mark.versions
def test_shipped_physiological_head_neck_is_what_the_anatomy_gives_and_its_scene_rebuilds():
    shipped = json.loads(scene_path("head_neck_physio.json").read_text())
    assert_same_json(json.loads(json.dumps(build_head_neck())), shipped, "head_neck_physio.json")
    built = build_head_neck_spec(parse_chain(shipped), parse_head(shipped["head"])).compile()
    model = mujoco.MjModel.from_xml_path(str(scene_path("head_neck_physio.xml")))
    assert (built.nq, built.nv, built.nbody) == (model.nq, model.nv, model.nbody) == (22, 22, 14)
    for field in ("body_mass", "body_ipos", "body_inertia", "body_pos", "dof_armature", "numeric_data", "tendon_user"):
        np.testing.assert_allclose(getattr(built, field), getattr(model, field), rtol=1e-12, atol=1e-15)


def test_the_physiological_neck_carries_each_levels_own_constants():
    desc = json.loads(scene_path("head_neck_physio.json").read_text())
    for level in desc["levels"]:
        for e in level["elements"]:
            if e["name"] in LIGAMENTS:
                assert e["constants"] == SHIPPED["levels"][level["name"]][e["name"]]["constants"]
    assert desc["head"]["mass_kg"] == pytest.approx(4.4955)
