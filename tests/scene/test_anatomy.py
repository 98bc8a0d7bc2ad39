"""The per-level anatomy file and the generator of the physiological neck (mjjoint/scene/anatomy.py)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from mjjoint.resources import data_path, scene_path
from mjjoint.scene.anatomy import (
    ANATOMY_FILE,
    CARRIER,
    FACET_ANCHOR,
    carried_home,
    depth_ratio,
    facet_turn,
    level_names,
    section_5_1_forces,
)
from mjjoint.units import STANDARD_GRAVITY as GRAVITY
from mjjoint_reference.chain.chain_stack import turned_facets
from mjjoint_reference.joint.curves import parse_curve

ANATOMY = json.loads(data_path(ANATOMY_FILE).read_text())
JOINT = json.loads(data_path("c7t1_physiological.json").read_text())


def _numbers(node, ancestors=()):
    """Every number of the file with the chain of objects above it."""
    if isinstance(node, dict):
        for value in node.values():
            yield from _numbers(value, (*ancestors, node))
    elif isinstance(node, list):
        for value in node:
            yield from _numbers(value, ancestors)
    elif isinstance(node, int | float) and not isinstance(node, bool):
        yield node, ancestors


def test_every_number_has_a_source_or_a_scaled_mark():
    sources = ANATOMY["sources"]
    found = 0
    for value, ancestors in _numbers(ANATOMY):  # the sources' check values name their own entry
        owner = next((a for a in reversed(ancestors) if "source" in a or "scaled" in a), None)
        assert owner is not None, f"{value} has no source"
        assert "scaled" in owner or owner["source"] in sources, owner.get("source")
        found += 1
    assert found > 250  # the file is not empty of numbers (289 today)
    for src in sources.values():
        assert ("repository" in src and len(src["commit"]) == 40) or "url" in src or "file" in src or "obtained" in src


def test_every_level_is_there_and_scaled_marks_say_why():
    assert [lv["name"] for lv in ANATOMY["levels"]][::-1] == level_names()
    for lv in ANATOMY["levels"]:
        for entry in lv.values():
            if isinstance(entry, dict) and "scaled" in entry:
                assert len(entry["scaled"]) > 40 and "value" not in entry


def _level(chain, name):
    return next(lv for lv in chain["levels"] if lv["name"] == name)


def _inclination(level) -> float:
    """The facet tangent's angle to the T1-side end plate (disc anterior → posterior points) [deg], level frame."""
    x23 = level["initial"]["x23"]
    slope = parse_curve(level["facets"]["t1"], "t1").derivatives(x23)[1]
    tangent = math.radians(level["alpha_deg"]) + math.atan(slope)
    pts = {e["name"]: np.array(e["t1_point"]) for e in level["elements"]}
    d = pts["disc_posterior"] - pts["disc_anterior"]
    return math.degrees(math.atan2(d[1], d[0]) - tangent)


def test_shipped_levels_carry_the_published_depth_ratios_and_facet_differences():
    chain = json.loads(scene_path("head_neck_physio.json").read_text())
    ref = _level(chain, "C7-T1")
    width = lambda lv: np.linalg.norm(np.subtract(*[e["t1_point"] for e in lv["elements"][:2]]))  # noqa: E731
    assert _inclination(ref) == pytest.approx(54.5, abs=0.05)  # MODEL.md §12's reconstruction
    anchor = next(lv for lv in ANATOMY["levels"] if lv["name"] == FACET_ANCHOR)["facet_angle_to_transverse_deg"]
    for name in level_names():
        lv = _level(chain, name)
        depths = ANATOMY["vertebrae"]
        mean = 0.5 * (depths[lv["superior"]]["endplate_depth_inferior_mm"]["value"]
                      + depths[lv["inferior"]]["endplate_depth_superior_mm"]["value"])
        assert width(lv) / width(ref) == pytest.approx(mean / 16.35, rel=1e-12)  # C7-T1: (16.3 + 16.4) / 2
        published = next(a for a in ANATOMY["levels"] if a["name"] == name)["facet_angle_to_transverse_deg"]
        change = published["value"] - anchor["value"] if "value" in published else 0.0
        assert _inclination(lv) - _inclination(ref) == pytest.approx(change, abs=1e-9)
    assert depth_ratio(ANATOMY, "C2-C3") == pytest.approx(15.05 / 16.35)
    assert facet_turn(ANATOMY, "C4-C5") == pytest.approx(math.radians(45.0 - 40.15))  # flatter: counter-clockwise


def _c7_inertial(obj, p):
    """A C7-frame point in the level frame at the x-ray state (contact coincidence, MODEL.md §3)."""
    alpha = math.radians(obj["alpha_deg"])
    rot = lambda a: np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])  # noqa: E731
    x23, x32 = obj["initial"]["x23"], obj["initial"]["x32"]
    y23 = parse_curve(obj["facets"]["t1"], "t1").derivatives(x23)[0]
    c = np.array(obj["t1_facet_origin"]) + rot(alpha) @ [x23, y23]
    q = np.array([x32, parse_curve(obj["facets"]["c7"], "c7").derivatives(x32)[0]])
    return c + rot(alpha + obj["initial"]["gamma"]) @ (np.asarray(p) - q)


@pytest.mark.parametrize("delta_deg", [-13.0, 4.85])
def test_turned_facets_keep_every_body_point_and_turn_only_the_facets(delta_deg):
    turned = turned_facets(JOINT, math.radians(delta_deg))
    for a, b in zip(JOINT["elements"], turned["elements"], strict=True):
        assert a["t1_point"] == b["t1_point"]
        np.testing.assert_allclose(_c7_inertial(turned, b["c7_point"]), _c7_inertial(JOINT, a["c7_point"]), atol=1e-15)
    np.testing.assert_allclose(_c7_inertial(turned, turned["c7_load_point"]),
                               _c7_inertial(JOINT, JOINT["c7_load_point"]), atol=1e-15)
    assert _inclination(JOINT) - _inclination(turned) == pytest.approx(delta_deg, abs=1e-9)


def test_the_carried_home_is_the_neutral_state_under_no_moment_and_carries_the_head():
    chain = {k: v for k, v in json.loads(scene_path("head_neck_physio.json").read_text()).items() if k != "head"}
    weight = json.loads(data_path("neck/head.json").read_text())["mass_kg"] * GRAVITY
    neutral = section_5_1_forces(chain, (0.0, -weight, 0.0))
    for level in neutral:  # the shipped chain holds the posterior disc at its neutral force: there the arch is 1 N
        assert level[CARRIER] == pytest.approx(1.0, rel=1e-6)  # the held force is rounded to 1e-6 N
    moment = 0.0184 * weight
    loaded = section_5_1_forces(carried_home(chain, weight), (0.0, -weight, moment))
    for level, plain in zip(loaded, neutral, strict=True):
        assert level[CARRIER] > 1.5 and level["disc_anterior"] > plain["disc_anterior"]  # the moment is carried


def test_each_levels_neutral_angle_is_the_source_postures_slope_difference_recorded_not_used():
    """levels.json's neutral_angle_deg (issue 24's lordosis, not yet applied: docs/CHAIN.md §9) is the inferior
    vertebra's end-plate slope less the superior's in cspinemodel's neutral posture; the neck it describes is lordotic
    from C7 to C3 (each level extended) with C2-C3 flexed (C2's inferior end plate), 10.8 deg from C2 to T1."""
    vertebrae = ANATOMY["vertebrae"]
    total = 0.0
    for lv in ANATOMY["levels"]:
        angle = lv["neutral_angle_deg"]
        slope = {v: vertebrae[lv[v]]["inferior_endplate_slope_deg"]["value"] for v in ("inferior", "superior")}
        assert angle["value"] == pytest.approx(slope["inferior"] - slope["superior"], abs=0.006)
        assert angle["used"] is False and angle["source"] == "cspinemodel_orientation"
        assert (angle["value"] < 0) == (lv["name"] == "C2-C3")
        total += angle["value"]
    assert total == pytest.approx(vertebrae["T1"]["inferior_endplate_slope_deg"]["value"]
                                  - vertebrae["C2"]["inferior_endplate_slope_deg"]["value"], abs=0.03)
    assert 5.0 < total < 20.0
