"""The two-joint upper neck (C0-C1, C1-C2, C1 a body): its description on both sides, the engine's hinge law, the
scene (docs/CHAIN.md §8)."""

from __future__ import annotations

import json
import math

import mujoco
import numpy as np
import pytest

from mjjoint.cli.app import main
from mjjoint.errors import ExitCode, InputError
from mjjoint.resources import data_path, scene_path
from mjjoint.scene.chain import parse_chain
from mjjoint.scene.head_neck import (
    C1_BODY,
    C1_JOINT,
    HEAD_BODY,
    TWO_JOINT_HEAD,
    HingeLaw,
    build_head_neck_spec,
    parse_head,
    read_head,
)
from mjjoint.units import STANDARD_GRAVITY
from mjjoint_reference import InputError as ReferenceInputError
from mjjoint_reference.head_neck.head import parse_head as reference_head

TWO = json.loads(data_path(TWO_JOINT_HEAD).read_text())
LUMPED = json.loads(data_path("neck/head.json").read_text())


def test_a_piecewise_law_passes_through_its_points_and_continues_with_its_last_slope_on_both_sides():
    law = parse_head(TWO).upper_neck.law("C0C1")
    ref = reference_head(TWO).upper_neck.laws[0]
    for points, sign in ((TWO["upper_neck"]["C0C1"]["flexion_deg_at_Nm"], 1.0),
                         (TWO["upper_neck"]["C0C1"]["extension_deg_at_Nm"], -1.0)):
        for m, deg in points:
            a = sign * math.radians(deg)
            assert float(law.moment(a)) == pytest.approx(-sign * m, rel=1e-12)
            assert ref.curve(a) == pytest.approx(-sign * m, rel=1e-12)
        (m1, d1), (m2, d2) = points[-2:]
        beyond = sign * math.radians(d2 + (d2 - d1))
        assert float(law.moment(beyond)) == pytest.approx(-sign * (2 * m2 - m1), rel=1e-9)
        mid = sign * math.radians((d1 + d2) / 2)
        assert float(law.moment(mid)) == ref.curve(mid) == pytest.approx(-sign * (m1 + m2) / 2, rel=1e-12)


def test_the_bilinear_form_is_the_two_point_piecewise_law_to_the_bit():
    bilinear = parse_head(LUMPED).upper_neck.laws[0]
    piecewise = parse_head({**LUMPED, "upper_neck": {**LUMPED["upper_neck"], "model": "piecewise_linear"}})
    angles = np.radians(np.linspace(-40.0, 40.0, 161))
    assert np.array_equal(bilinear.moment(angles), piecewise.upper_neck.laws[0].moment(angles))
    (ma, ta), (mb, tb) = bilinear.flexion
    x = angles[angles > 0]
    old = np.where(x <= ta, x * ma / ta, ma + (x - ta) * (mb - ma) / (tb - ta))  # the former hinge's arithmetic
    assert np.array_equal(-old, bilinear.moment(x))


def _bad(change: dict) -> dict:
    out = json.loads(json.dumps(TWO))
    for path, value in change.items():
        node = out
        *head, last = path.split(".")
        for key in head:
            node = node[key]
        node[last] = value
    return out


@pytest.mark.parametrize(("path", "value"), [
    ("upper_neck.C1.mass_kg", 3.0),
    ("upper_neck.C1.inertia_kg_m2", [1e-4, 1e-4, 1e-2]),
    ("upper_neck.c0c1_m", [0.01]),
    ("upper_neck.C0C1.flexion_deg_at_Nm", [[1.0, 5.0], [0.5, 6.0]]),
    ("upper_neck.C1C2.extension_deg_at_Nm", [[0.1 * k, float(k)] for k in range(1, 10)]),
    ("upper_neck.C1C2.model", "cubic"),
    ("upper_neck.C0C1.tested_moment_Nm", -1.0),
])
def test_bad_two_joint_necks_name_the_field_on_both_sides(path, value):
    field = f"head.{path}"
    with pytest.raises(InputError) as err:
        parse_head(_bad({path: value}))
    assert err.value.field == field
    with pytest.raises(ReferenceInputError) as err:
        reference_head(_bad({path: value}))
    assert err.value.field == field


def test_a_two_joint_neck_without_its_second_law_is_refused_on_both_sides():
    bad = _bad({})
    del bad["upper_neck"]["C1C2"]
    with pytest.raises(InputError) as err:
        parse_head(bad)
    assert err.value.field == "head.upper_neck.C1C2"
    with pytest.raises(ReferenceInputError) as err:
        reference_head(bad)
    assert err.value.field == "head.upper_neck.C1C2"


def test_a_bad_upper_neck_in_a_chain_file_exits_2_naming_file_and_field(tmp_path, capsys):
    desc = json.loads(scene_path("head_neck_physio.json").read_text())
    desc["head"]["upper_neck"]["C1"]["mass_kg"] = -1
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(desc))
    assert main(["chain", str(path), "--out", str(tmp_path / "bad.xml")]) == ExitCode.INPUT
    err = capsys.readouterr().err
    assert "head.upper_neck.C1.mass_kg" in err and "bad.json" in err


def test_the_scene_puts_c1_between_c2_and_the_head_and_reads_back_what_it_was_given():
    desc = json.loads(scene_path("head_neck_physio.json").read_text())
    head = parse_head(desc["head"])
    model = build_head_neck_spec(parse_chain(desc), head).compile()
    c1, skull = model.body(C1_BODY), model.body(HEAD_BODY)
    assert skull.parentid[0] == c1.id and model.body(c1.parentid[0]).name == "C2"
    assert model.jnt_bodyid[model.joint(C1_JOINT).id] == c1.id
    a = head.upper_neck.atlas
    np.testing.assert_allclose(skull.pos, [a.c0c1[0], 0.0, a.c0c1[1]])
    np.testing.assert_allclose(c1.ipos, [a.com[0], 0.0, a.com[1]])
    assert c1.mass[0] == a.mass
    assert read_head(model) == head
    # the preloads: each hinge holds the weights above it upright
    g = STANDARD_GRAVITY
    c0c1, c1c2 = head.preloads
    assert c0c1 == pytest.approx(-head.com[0] * head.mass * g, rel=1e-12)
    assert c1c2 == pytest.approx(-(head.mass * (a.c0c1[0] + head.com[0]) + a.mass * a.com[0]) * g, rel=1e-12)


def test_the_shipped_physiological_scene_carries_the_two_joint_neck():
    model = mujoco.MjModel.from_xml_path(str(scene_path("head_neck_physio.xml")))
    head = read_head(model)
    assert not head.upper_neck.lumped and head == parse_head(TWO)
    assert isinstance(head.upper_neck.law("C1C2"), HingeLaw)
    assert {law.tested_moment for law in head.upper_neck.laws} == {3.5}


def test_each_joints_tested_range_ends_the_validity_horizon_on_its_own(tmp_path):
    """A C1-C2 law tested only to 0.01 N m: its moment passes that first, and the horizon is that joint's, while
    C0-C1 (tested to 3.5 N m) stays inside; both moments are the columns the plugin's laws give."""
    from mjjoint.engine.scene import Scene
    from mjjoint.impact.pulse import Pulse
    from mjjoint.impact.run import RangeWarning, run_impact
    from mjjoint.scene.head_neck import write_head_neck_scene

    desc = json.loads(scene_path("head_neck.json").read_text())
    head = {k: v for k, v in TWO.items() if k != "schema"}
    head["upper_neck"] = {**head["upper_neck"], "C1C2": {**head["upper_neck"]["C1C2"], "tested_moment_Nm": 0.01}}
    path = tmp_path / "tested.xml"
    write_head_neck_scene(parse_chain(desc), parse_head(head), path)
    t = np.linspace(0.0, 0.02, 21)
    with pytest.warns(RangeWarning):
        result = run_impact(Scene(str(path)), Pulse(t, -2 * STANDARD_GRAVITY * t / t[-1], 0 * t, 0 * t))
    c = result.columns
    law = parse_head(head).upper_neck
    np.testing.assert_allclose(c["c1c2_moment"], law.law("C1C2").moment(np.radians(c["c1c2_rot_deg"])), atol=1e-12)
    limit = result.validity.limited_by()
    assert limit.kind == "extrapolated" and limit.subject == "C1-C2 moment" and limit.limit == 0.01
    first = int(np.argmax(np.abs(c["c1c2_moment"]) > 0.01))
    assert result.validity.valid_until == pytest.approx(c["t"][first])
    assert np.max(np.abs(c["c0c1_moment"])) < 3.5
    assert not any(n.subject == "C0-C1 moment" for n in result.warnings)
