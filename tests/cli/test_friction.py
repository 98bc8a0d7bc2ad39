"""Frictions a new user's trial met on the command line: each bad input says what the file is and what to do."""

from __future__ import annotations

import pytest

from mjjoint.errors import ExitCode
from tests.helpers import ASSETS, DATA, run_cli


@pytest.mark.parametrize("command", [["run"], ["compare"], ["export-joint"], ["impact"]])
def test_a_joint_description_given_as_a_scene_names_the_command_that_builds_it(command, capsys):
    joint = DATA / "c7t1_paper.json"
    assert run_cli([*command, joint]) == ExitCode.INPUT
    err = capsys.readouterr().err
    assert "joint description" in err and f"mjjoint scene {joint} --out SCENE.xml" in err
    assert "XML parse error" not in err and "Traceback" not in err


def test_a_chain_description_given_to_run_names_mjjoint_chain(capsys):
    assert run_cli(["run", ASSETS / "head_neck.json"]) == ExitCode.INPUT
    err = capsys.readouterr().err
    assert "chain description" in err and f"mjjoint chain {ASSETS / 'head_neck.json'}" in err


def test_another_json_given_as_a_scene_names_both_builders(tmp_path, capsys):
    (tmp_path / "x.json").write_text("{}")
    assert run_cli(["compare", tmp_path / "x.json"]) == ExitCode.INPUT
    err = capsys.readouterr().err
    assert "not an MJCF scene" in err and "mjjoint scene JOINT.json" in err and "mjjoint chain CHAIN.json" in err
