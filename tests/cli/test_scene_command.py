"""``mjjoint scene JOINT.json --out SCENE.xml``: the shipped joint gives the shipped scene, an edited joint runs at
once, and the law constants named beside the tendon user data must agree with them."""

from __future__ import annotations

import json

import mujoco
import numpy as np
import pytest

from tests.helpers import ASSETS, DATA, run_cli
from tests.same_meaning import assert_same_arrays, assert_same_text

SHORT = 7  # rows of the shipped ramp used for the quick comparisons


def _short_loads(tmp_path) -> str:
    lines = (DATA / "loads_ramp.csv").read_text().splitlines()
    body = [ln for ln in lines if not ln.startswith("#")]
    path = tmp_path / "short.csv"
    path.write_text("# units: lb-in-s\n" + "\n".join(body[:SHORT + 1]) + "\n")
    return str(path)


def _body(path) -> str:
    """The MJCF without its first two lines (the model name and the header comment)."""
    return "\n".join(path.read_text().splitlines()[2:])


@pytest.mark.versions
def test_shipped_joint_gives_the_shipped_scenes(tmp_path, capsys):
    for facets, shipped in (("exact", "c7t1.xml"), ("circle", "c7t1_circle.xml")):
        out = tmp_path / f"{facets}.xml"
        assert run_cli(["scene", DATA / "c7t1_paper.json", "--facets", facets, "--out", out]) == 0
        assert_same_text(_body(out), _body(ASSETS / shipped), shipped)
        a, b = mujoco.MjModel.from_xml_path(str(out)), mujoco.MjModel.from_xml_path(str(ASSETS / shipped))
        assert_same_arrays(a, b, ("tendon_user", "numeric_data", "eq_data", "body_pos", "site_pos", "jnt_axis",
                                  "body_mass"), shipped)
    assert "wrote" in capsys.readouterr().out
    assert run_cli(["compare", tmp_path / "exact.xml", "--loads", _short_loads(tmp_path)]) == 0  # the 1e-4 bound


def test_edited_joint_runs_at_once(tmp_path, capsys):
    joint = json.loads((DATA / "c7t1_paper.json").read_text())
    pll = next(e for e in joint["elements"] if e["name"] == "posterior_longitudinal_ligament")
    pll["constants"][1] *= 1.3
    joint["alpha_deg"] = -28.0
    edited = tmp_path / "edited.json"
    edited.write_text(json.dumps(joint))
    scene = tmp_path / "edited.xml"
    assert run_cli(["scene", edited, "--facets", "circle", "--out", scene]) == 0
    model = mujoco.MjModel.from_xml_path(str(scene))
    a2 = model.numeric("mjjoint_elem6_A2").data[0]
    assert a2 == model.tendon_user[model.tendon("elem6").id, 3]  # the named constant is the user field A2
    np.testing.assert_allclose(a2, pll["constants"][1] * 4.4482216152605 / 0.0254, rtol=1e-14)
    capsys.readouterr()
    assert run_cli(["compare", scene, "--loads", _short_loads(tmp_path), "--json"]) == 0  # the 1e-6 bound
    assert json.loads(capsys.readouterr().out)["pass"] is True


def test_named_constants_that_disagree_with_the_user_data_are_refused(tmp_path, capsys):
    text = (ASSETS / "c7t1.xml").read_text()
    edited = text.replace('name="mjjoint_elem6_A2" size="1" data="', 'name="mjjoint_elem6_A2" size="1" data="1', 1)
    assert edited != text
    scene = tmp_path / "hand_edited.xml"
    scene.write_text(edited)
    assert run_cli(["compare", scene]) == 2
    err = capsys.readouterr().err
    assert "hand_edited.xml" in err and "mjjoint_elem6_A2" in err and "mjjoint scene" in err


def test_a_chain_description_is_pointed_to_the_chain_command(tmp_path, capsys):
    out = tmp_path / "c.xml"
    assert run_cli(["scene", ASSETS / "c2t1.json", "--out", out]) == 2
    err = capsys.readouterr().err
    assert "c2t1.json" in err and "mjjoint chain" in err and not out.exists()


def test_bad_joint_and_bad_out_exit_2_before_building(tmp_path, capsys):
    joint = json.loads((DATA / "c7t1_paper.json").read_text())
    joint["elements"][0]["kind"] = "spring"
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(joint))
    assert run_cli(["scene", bad, "--out", tmp_path / "x.xml"]) == 2
    err = capsys.readouterr().err
    assert "bad.json" in err and "elements[0].kind" in err and not (tmp_path / "x.xml").exists()
    assert run_cli(["scene", DATA / "c7t1_paper.json", "--out", tmp_path / "no" / "x.xml"]) == 2
    assert "--out" in capsys.readouterr().err
