"""``mjjoint impact`` and ``mjjoint chain`` of a description with a head (mjjoint/cli/impact.py, chain.py)."""

from __future__ import annotations

import json

import mujoco
import numpy as np

from mjjoint.cli.app import main
from mjjoint.errors import ExitCode
from mjjoint.resources import scene_path


def test_impact_writes_history_summary_and_figures(tmp_path, capsys):
    out = tmp_path / "imp"
    code = main(["impact", str(scene_path("head_neck.xml")), "--out", str(out), "--duration", "0.004", "--json"])
    assert code == ExitCode.OK
    info = json.loads(capsys.readouterr().out)
    assert {p.name for p in out.iterdir()} == {"impact.csv", "summary.json", "kinematics.png", "levels.png"}
    assert info == json.loads((out / "summary.json").read_text())
    assert info["nbdl"]["fit_or_proof"].startswith("proof") and info["reference"].startswith("pending")
    assert set(info["nij"]["per_mode"]) == {"NTE", "NTF", "NCE", "NCF"}
    rows = [ln for ln in (out / "impact.csv").read_text().splitlines() if not ln.startswith("#")]
    assert len(rows) == 1 + 9 and rows[0].startswith("t,T1_x,T1_z,T1_rot_deg,head_rot_deg")


def test_impact_refuses_a_scene_without_a_head(tmp_path, capsys):
    assert main(["impact", str(scene_path("c7t1.xml")), "--duration", "0.001"]) == ExitCode.INPUT
    assert "head" in capsys.readouterr().err


def test_chain_command_builds_the_shipped_head_neck_scene(tmp_path, capsys):
    path = tmp_path / "hn.xml"
    assert main(["chain", str(scene_path("head_neck.json")), "--out", str(path)]) == ExitCode.OK
    built, shipped = mujoco.MjModel.from_xml_path(str(path)), mujoco.MjModel.from_xml_path(
        str(scene_path("head_neck.xml")))
    np.testing.assert_array_equal(built.body_mass, shipped.body_mass)
    np.testing.assert_array_equal(built.numeric_data, shipped.numeric_data)
    assert "a head" in capsys.readouterr().out
