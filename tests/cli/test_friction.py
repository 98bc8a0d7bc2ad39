"""Frictions a new user's trial met on the command line: each bad input says what the file is and what to do."""

from __future__ import annotations

import pytest

import mjjoint.cli.reference
from mjjoint.cli.commands import COMMANDS
from mjjoint.errors import ExitCode
from tests.helpers import ASSETS, DATA, ROOT, run_cli, run_command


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


@pytest.mark.parametrize("description, kind", [(DATA / "c7t1_paper.json", "joint"),
                                               (ASSETS / "head_neck.json", "chain")])
def test_a_joint_or_chain_description_given_to_sweep_says_what_it_is(description, kind, tmp_path, capsys):
    assert run_cli(["sweep", description, "--out", tmp_path / "s.parquet", "--workers", "1"]) == ExitCode.INPUT
    err = capsys.readouterr().err
    assert f"this is a {kind} description, not a sweep description (docs/SWEEP.md)" in err
    assert "one of the keys" not in err
    assert not (tmp_path / "s.parquet").exists()


def test_a_chain_description_given_as_an_impact_sweep_says_what_it_is(tmp_path, capsys):
    chain = ASSETS / "head_neck.json"
    assert run_cli(["impact", chain, "--sweep", chain, "--out", tmp_path / "o"]) == ExitCode.INPUT
    assert "this is a chain description, not an impact sweep description" in capsys.readouterr().err


def test_sweep_report_on_a_missing_file_says_no_such_file(tmp_path, capsys):
    missing = tmp_path / "ch5.parquet.bak"
    assert run_cli(["sweep-report", missing, "--out", tmp_path / "r"]) == ExitCode.INPUT
    err = capsys.readouterr().err
    assert f"{missing}: field 'RESULTS'" in err and "got 'no such file'" in err



@pytest.mark.parametrize("value", ["-1e-5", "-1E-05", "-.5e-3"])
def test_a_negative_time_step_in_exponent_notation_gets_the_range_message(value, capsys):
    """argparse alone takes -1e-5 for an unknown option ("expected one argument"); it reaches the checker."""
    for argv in (["compare", ASSETS / "c7t1.xml", "--timestep", value], ["impact", ASSETS / "head_neck.xml",
                                                                         "--timestep", value]):
        with pytest.raises(SystemExit) as exit_:
            run_cli(argv)
        assert exit_.value.code == ExitCode.INPUT
        err = capsys.readouterr().err
        assert f"expected a number of seconds in (0, 1e-3], got '{value}'" in err and "expected one argument" not in err


def test_mjjoint_without_a_command_lists_every_command_with_its_summary(capsys):
    assert run_cli([]) == ExitCode.INPUT
    err = capsys.readouterr().err
    assert err.startswith("usage: mjjoint") and "no command given" in err
    listed = {line.split()[0]: " ".join(line.split()[1:]) for line in err.splitlines() if line.startswith("  ")}
    assert listed == {name: text for name, (_, text) in COMMANDS.items()}



def _help(command: str, capsys) -> str:
    """``mjjoint COMMAND --help``, its line breaks made spaces."""
    with pytest.raises(SystemExit):
        run_cli([command, "--help"])
    return " ".join(capsys.readouterr().out.split())


def test_the_help_of_run_states_the_exit_statuses_as_compare_does(capsys):
    statuses = "Exit status 0 when every bound holds, 1 when one is exceeded, 2 for bad input, 3 when"
    assert statuses in _help("run", capsys) and statuses in _help("compare", capsys)


def test_segment_test_direction_has_a_help_text(capsys):
    assert "--direction {flexion,extension,both} the sign of the moments" in _help("segment-test", capsys)


def test_impact_help_shows_the_default_pulse_from_the_repository_root(capsys):
    text = _help("impact", capsys)
    assert "mjjoint/data/neck/nbdl_15g/pulse_t1_mean.csv" in text
    assert (ROOT / "mjjoint/data/neck/nbdl_15g/pulse_t1_mean.csv").is_file()


class _Solved(Exception):
    """Raised in place of the reference's solve: carries the facet constraint it was given."""


@pytest.mark.parametrize("given, solved", [("equality", "bilateral"), ("contact", "unilateral"),
                                           ("bilateral", "bilateral"), ("unilateral", "unilateral")])
def test_reference_accepts_the_engines_facet_names_as_its_own(given, solved, monkeypatch, tmp_path):
    def solver_model(joint, row0):
        raise _Solved(joint.facet_contact)

    monkeypatch.setattr(mjjoint.cli.reference, "SolverModel", solver_model)
    with pytest.raises(_Solved) as solve:
        run_command(["reference", DATA / "c7t1_paper.json", DATA / "loads_fast.csv", "--facet", given,
                     "--no-velocity", "--out", tmp_path / "r.csv"])
    assert solve.value.args == (solved,)


def test_reference_help_says_equality_and_contact_are_bilateral_and_unilateral(capsys):
    text = _help("reference", capsys)
    assert "--facet {bilateral,unilateral,equality,contact}" in text
    assert "equality and contact, the names run, compare and impact use, are the same two" in text


@pytest.mark.parametrize("units, names", [("lb-in-s", ("lb", "lb/in", "lb/in²", "lb/in³", "lb·s/in²")),
                                          ("N-m-s", ("N", "N/m", "N/m²", "N/m³", "N·s/m²"))])
def test_fit_prints_each_constant_with_its_unit(units, names, tmp_path, capsys):
    """Eq 2.1's A_k: force / length^(k-1) for A1..A4, force·s/length² for A5 of the x·ẋ reading (MODEL.md §10)."""
    records = tmp_path / "all.csv"
    rows = [f"a,{k * 0.01:.2f},{k * 0.002:.4f},{2.4 + 489 * k * 0.002 + 18218 * (k * 0.002) ** 2:.4f}"
            for k in range(25)]
    records.write_text("# units: lb-in-s\ntest,t,x,F\n" + "\n".join(rows) + "\n")
    assert run_cli(["fit", records, "--units", units, "--out-figure", tmp_path / "f.png"]) == ExitCode.OK
    lines = [line.split() for line in capsys.readouterr().out.splitlines() if line.startswith("  A")]
    assert [(line[0], line[-1]) for line in lines[:5]] == [(f"A{k}", n) for k, n in enumerate(names, start=1)]
