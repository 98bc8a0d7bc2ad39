"""The shipped HYOID 1.2 muscle file and its transcriber (mjjoint/data/neck/muscles/README.md)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from mjjoint.errors import InputError
from mjjoint.tools.hyoid_muscles import BODY_MAP, SCHEMA, main, transcribe

SHIPPED = Path(__file__).parents[2] / "mjjoint" / "data" / "neck" / "muscles" / "hyoid12.json"
MJJOINT_BODIES = {"head", "C1", "C2", "C3", "C4", "C5", "C6", "C7", "T1"}

MODEL = """<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="40000">
  <Model name="tiny">
    <JointSet><objects>
      <CustomJoint name="aux1jnt">
        <socket_parent_frame>cerv2_offset</socket_parent_frame>
        <socket_child_frame>cerv1_offset</socket_child_frame>
        <coordinates><Coordinate name="aux1jnt_r3"><default_value>0.25</default_value></Coordinate></coordinates>
        <frames>
          <PhysicalOffsetFrame name="cerv2_offset"><socket_parent>/bodyset/cerv2</socket_parent>
            <translation>0.001 0.02 0</translation><orientation>0 0 0.1</orientation></PhysicalOffsetFrame>
          <PhysicalOffsetFrame name="cerv1_offset"><socket_parent>/bodyset/cerv1</socket_parent>
            <translation>0 0 0</translation><orientation>0 0 0</orientation></PhysicalOffsetFrame>
        </frames>
      </CustomJoint>
    </objects></JointSet>
    <ForceSet><objects>
      <Millard2012EquilibriumMuscle name="rect_L">
        <GeometryPath><PathPointSet><objects>
          <PathPoint name="p1"><socket_parent_frame>/bodyset/cerv2</socket_parent_frame>
            <location>0.01 -0.002 -0.003</location></PathPoint>
          <PathPoint name="p2"><socket_parent_frame>/bodyset/skull</socket_parent_frame>
            <location>-0.04 0.05 -0.006</location></PathPoint>
        </objects></PathPointSet></GeometryPath>
        <max_isometric_force>42.5</max_isometric_force>
        <optimal_fiber_length>0.031</optimal_fiber_length>
        <tendon_slack_length>0.004</tendon_slack_length>
        <pennation_angle_at_optimal>0.1</pennation_angle_at_optimal>
        <minimum_activation>0.01</minimum_activation>
      </Millard2012EquilibriumMuscle>
    </objects></ForceSet>
  </Model>
</OpenSimDocument>
"""


@pytest.fixture(scope="module")
def shipped() -> dict:
    return json.loads(SHIPPED.read_text(encoding="utf-8"))


def test_a_hand_written_model_transcribes_to_its_numbers(tmp_path):
    model = tmp_path / "tiny.osim"
    model.write_text(MODEL, encoding="utf-8")
    result = transcribe(model)
    assert result["schema"] == SCHEMA
    (muscle,) = result["muscles"]
    assert muscle["name"] == "rect_L" and muscle["side"] == "left" and muscle["pair"] == "rect"
    assert muscle["max_isometric_force_N"] == 42.5
    assert muscle["optimal_fiber_length_m"] == 0.031
    assert muscle["tendon_slack_length_m"] == 0.004
    assert muscle["pennation_angle_at_optimal_rad"] == 0.1
    assert muscle["max_contraction_velocity_per_s"] is None
    assert [(point["body"], point["location_m"]) for point in muscle["path"]] == [
        ("C2", [0.01, -0.002, -0.003]), ("head", [-0.04, 0.05, -0.006])]
    (joint,) = result["joints"]
    assert joint["parent_offset"] == {"body": "cerv2", "translation_m": [0.001, 0.02, 0.0],
                                      "orientation_rad": [0.0, 0.0, 0.1]}
    assert joint["coordinate_defaults"] == {"aux1jnt_r3": 0.25}


def test_the_command_writes_the_file_whole(tmp_path):
    model = tmp_path / "tiny.osim"
    model.write_text(MODEL, encoding="utf-8")
    out = tmp_path / "muscles.json"
    main([str(model), "--out", str(out)])
    assert json.loads(out.read_text(encoding="utf-8")) == transcribe(model)
    assert not list(tmp_path.glob("*.partial"))


@pytest.mark.parametrize(("change", "field"), [
    (("/bodyset/skull", "/bodyset/hyoid"), "muscle rect_L.p2"),
    (("<max_isometric_force>42.5", "<max_isometric_force>strong"), "muscle rect_L.max_isometric_force"),
    (("<length_units>", "<length_units>"), None),
])
def test_bad_models_name_the_muscle_and_the_field(tmp_path, change, field):
    model = tmp_path / "bad.osim"
    model.write_text(MODEL.replace(*change), encoding="utf-8")
    if field is None:  # an unchanged model transcribes
        transcribe(model)
        return
    with pytest.raises(InputError) as raised:
        transcribe(model)
    assert raised.value.field == field


def test_shipped_file_has_the_72_muscles_in_mirrored_pairs(shipped):
    muscles = {muscle["name"]: muscle for muscle in shipped["muscles"]}
    assert len(muscles) == 72
    left = [name for name in muscles if name.endswith("_L")]
    assert len(left) == 36
    asymmetric = {}
    for name in left:
        mirror, twin = muscles[name], muscles[name.removesuffix("_L")]
        for key in ("max_isometric_force_N", "optimal_fiber_length_m", "tendon_slack_length_m",
                    "pennation_angle_at_optimal_rad"):
            assert mirror[key] == twin[key], (name, key)
        assert [point["body"] for point in mirror["path"]] == [point["body"] for point in twin["path"]]
        for a, b in zip(mirror["path"], twin["path"], strict=True):
            reflected = [b["location_m"][0], b["location_m"][1], -b["location_m"][2]]
            gap = max(abs(x - y) for x, y in zip(a["location_m"], reflected, strict=True))
            if gap:
                asymmetric[name] = gap
    # the source's one asymmetry (README): three hyoid-side points on C1, by at most 1.21 mm
    assert set(asymmetric) == {"Geniohyoid_L", "Stylohyoid_Lat_L", "Stylohyoid_Med_L"}
    assert max(asymmetric.values()) < 1.21e-3


def test_shipped_parameters_are_physical_and_every_point_is_on_a_mapped_body(shipped):
    assert set(shipped["body_map"].values()) == MJJOINT_BODIES and shipped["body_map"] == BODY_MAP
    for muscle in shipped["muscles"]:
        assert 0.0 < muscle["max_isometric_force_N"] < 1000.0
        assert 0.005 < muscle["optimal_fiber_length_m"] < 0.3
        assert 0.0 <= muscle["tendon_slack_length_m"] < 0.3
        assert 0.0 <= muscle["pennation_angle_at_optimal_rad"] < 0.6
        assert len(muscle["path"]) >= 2
        assert {point["body"] for point in muscle["path"]} <= MJJOINT_BODIES
        # a muscle spans at least one joint: its ends are on different mjjoint bodies
        assert muscle["path"][0]["body"] != muscle["path"][-1]["body"]
