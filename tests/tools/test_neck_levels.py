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
    CAPSULE,
    CAPSULE_ID,
    CAPSULE_SPAN_M,
    DISC_MOMENTS_NM,
    DISCS_FILE,
    GROUPS,
    MIN_LEVEL_SPECIMENS,
    NO_SEGMENT_DATA_RULE,
    THROUGH_FAILURE,
    build_discs,
    build_head_neck,
    build_ligaments,
    failure_law,
)
from mjjoint.tools.physiological import LIGAMENTS
from mjjoint.validation.data import load_ligament_curves
from mjjoint.validation.elements import ELEMENT_DATA, POOLED, data_curves
from mjjoint.validation.failure_laws import LAWS_FILE
from mjjoint.validation.levels import data_set, subjects
from mjjoint.validation.segment import run_reference
from tests.recorded_versions import on_recorded_versions
from tests.same_meaning import assert_same_json

SHIPPED = json.loads(data_path(LIGAMENTS_FILE).read_text())
DISCS = json.loads(data_path(DISCS_FILE).read_text())


@pytest.mark.versions
def test_shipped_ligament_file_is_what_the_fits_give_and_says_it_is_calibration():
    """The fits' constants are written rounded (6 decimals): on the recorded versions and kernels the rebuilt file
    is the shipped one at 1e-12; elsewhere a constant a hair from a rounding boundary may land one unit of its last
    decimal away (tests/same_meaning.py)."""
    assert_same_json(build_ligaments(), SHIPPED, LIGAMENTS_FILE, rounded=not on_recorded_versions())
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


def test_the_physiological_neck_carries_each_levels_own_constants_and_its_pll_on_its_law_through_failure():
    desc = json.loads(scene_path("head_neck_physio.json").read_text())
    laws = json.loads(data_path(LAWS_FILE).read_text())["laws"]
    assert set(THROUGH_FAILURE) == {"posterior_longitudinal_ligament"}
    for level in desc["levels"]:
        for e in level["elements"]:
            if e["name"] in THROUGH_FAILURE:  # the law file's fit, axial, its 1 N preload kept; no Eq 2.1 left
                assert e["law"] == failure_law(laws, THROUGH_FAILURE[e["name"]], level["name"])
                assert e["element_model"] == "axial" and "constants" not in e and e["initial_force"] == 1.0
                own = laws[THROUGH_FAILURE[e["name"]]].get(level["name"], {}).get("fitted_on") == "level"
                assert level["calibration"]["ligaments"][e["name"]] == (level["name"] if own else POOLED)
            elif e["name"] in LIGAMENTS:
                assert e["constants"] == SHIPPED["levels"][level["name"]][e["name"]]["constants"]
    # a level without its own fit (C4-C5 has no P.L.L. law of its own) takes the pooled one
    assert "C4-C5" not in laws["posterior_longitudinal"]
    assert failure_law(laws, "posterior_longitudinal", "C4-C5")["kind"] == "ligament_failure"
    pooled = next(v for v in laws["posterior_longitudinal"].values() if v["fitted_on"] == POOLED)
    assert failure_law(laws, "posterior_longitudinal", "C4-C5") == failure_law(
        {"posterior_longitudinal": {"x": pooled}}, "posterior_longitudinal", "x")
    assert desc["head"]["mass_kg"] == pytest.approx(4.4955)


def test_each_levels_capsule_is_both_sides_of_its_own_data_or_the_pooled_and_every_law_rises_where_tested():
    from mjjoint.law.tissue import rising_branch

    curves = load_ligament_curves()
    for level in level_names():
        c = SHIPPED["levels"][level][CAPSULE]
        n = len(data_curves(curves, ELEMENT_DATA[CAPSULE], level))
        assert c["specimens_at_level"] == n and c["fitted_on_level"] == (level if n >= MIN_LEVEL_SPECIMENS else POOLED)
        assert c["sides"] == 2 and c["constants"] == pytest.approx([2.0 * a for a in c["constants_per_side"]],
                                                                   rel=1e-12, abs=2e-6)
        for group in GROUPS:  # each law on its rising branch over the whole range it was fitted on
            entry = SHIPPED["levels"][level][group]
            assert rising_branch(entry["constants"]).hi > entry["tested_range"][1], (level, group)
    assert [lv for lv in level_names() if SHIPPED["levels"][lv][CAPSULE]["fitted_on_level"] != POOLED] == [
        "C7-T1", "C5-C6", "C3-C4"]  # 6, 7, 7 specimens (sides counted); C6-C7 0, C4-C5 1, C2-C3 1


def test_each_capsule_lies_along_its_levels_facet_through_the_landmark_joint_centre_and_restrains_flexion():
    """The capsule element (docs/CHAIN.md §9): on the facet tangent at the home contact, centred on the recorded
    joint centre, 1 N at neutral; in the segment test at C7-T1 it pulls in flexion and is slack in extension."""
    from mjjoint.validation.levels import level_joint
    from mjjoint.validation.segment import choose_start, segment_loads
    from mjjoint_reference import Loads, parse_joint, solve_history
    from mjjoint_reference.joint.joint import frame_matrix

    desc = json.loads(scene_path("head_neck_physio.json").read_text())
    chain = {k: v for k, v in desc.items() if k != "head"}
    for k, level in enumerate(desc["levels"]):
        (cap,) = [e for e in level["elements"] if e["name"] == CAPSULE]
        assert (cap["id"], cap["kind"], cap["initial_force"]) == (CAPSULE_ID, "tension", 1.0)
        assert cap["constants"] == SHIPPED["levels"][level["name"]][CAPSULE]["constants"]
        j = parse_joint(level_joint(chain, k))
        y1, slope1, _ = j.t1_facet.derivatives(j.x23_0)
        y2 = j.c7_facet.derivatives(j.x32_0)[0]
        a, m = frame_matrix(j.alpha, 0.0, "exact"), frame_matrix(j.alpha, j.gamma_0, j.trig)
        o3 = np.asarray(j.t1_facet_origin) + a @ np.array([j.x23_0, y1]) - m @ np.array([j.x32_0, y2])
        p1, p2 = np.asarray(cap["t1_point"]), o3 + m @ np.asarray(cap["c7_point"])  # both in (x2, y2) at home
        tangent = a @ np.array([1.0, slope1])
        d = p2 - p1
        assert abs(d[0] * tangent[1] - d[1] * tangent[0]) / np.hypot(*tangent) < 1e-12  # along the facet
        assert np.linalg.norm(p2 - p1) == pytest.approx(CAPSULE_SPAN_M, rel=1e-9) and p2[0] < p1[0]  # up, forward
        geo = level["calibration"]["capsule_geometry"]
        np.testing.assert_allclose((p1 + p2) / 2.0, geo["joint_centre_t1_frame_m"], atol=1e-9)
    j = parse_joint(level_joint(chain, 0)).with_options(velocity_enabled=False)
    forces = {}
    for direction in ("flexion", "extension"):
        table, _ = segment_loads(j.units, direction, choose_start(j), 50.0, None)
        h = solve_history(j, Loads.from_arrays(*table.T, units=j.units), solver="full")
        last = [s for s in h.steps if s.record.converged][-1]  # 3.5 N m
        f = np.hypot(last.z[h.model.layout.fx], last.z[h.model.layout.fy])
        forces[direction] = float(f[[e.name for e in j.elements].index(CAPSULE)])
    assert forces["flexion"] > 10.0 and forces["extension"] == 0.0, forces
