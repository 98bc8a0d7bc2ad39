"""Edges a new user meets (issue 20): where results go, usage errors, folders given as files, shipped names."""

from __future__ import annotations

import pytest

import mjjoint.cli.impact
from mjjoint.errors import ExitCode
from tests.helpers import ASSETS, build_parser, run_cli

HEAD_NECK = ASSETS / "head_neck.xml"


def _no_impact_run(monkeypatch):
    def refuse(*a, **k):
        raise AssertionError("the impact ran before its --out was checked")

    monkeypatch.setattr(mjjoint.cli.impact, "run_impact", refuse)


@pytest.mark.parametrize("place", ["file", "under a file", "proc"])
def test_impact_refuses_an_out_it_cannot_write_before_the_run(tmp_path, capsys, monkeypatch, place):
    _no_impact_run(monkeypatch)
    blocker = tmp_path / "file"
    blocker.write_text("keep me")
    out = {"file": blocker, "under a file": blocker / "sub", "proc": "/proc/mjjoint_impact"}[place]
    assert run_cli(["impact", HEAD_NECK, "--duration", "0.001", "--out", out]) == ExitCode.INPUT
    err = capsys.readouterr().err
    assert "--out" in err and "Traceback" not in err
    assert blocker.read_text() == "keep me"


@pytest.mark.parametrize("argv", [
    ["impact", HEAD_NECK, "--timestep", "1"],
    ["impact", HEAD_NECK, "--timestep", "0"],
    ["compare", ASSETS / "c7t1.xml", "--mode", "dynamic", "--timestep", "1"],
    ["view", ASSETS / "c7t1.xml", "--timestep", "1"],
], ids=["impact", "impact-zero", "compare", "view"])
def test_a_time_step_out_of_range_is_a_usage_error_everywhere(capsys, monkeypatch, argv):
    _no_impact_run(monkeypatch)
    with pytest.raises(SystemExit) as exc:
        run_cli(argv)
    assert exc.value.code == ExitCode.INPUT
    assert "--timestep" in capsys.readouterr().err


def test_the_time_step_checker_is_one(capsys):
    for argv in (["impact", HEAD_NECK, "--timestep", "1"], ["compare", ASSETS / "c7t1.xml", "--timestep", "2"]):
        with pytest.raises(SystemExit):
            run_cli(argv)
        assert "expected a number of seconds in (0, 1e-3]" in capsys.readouterr().err


@pytest.mark.parametrize("argv", [
    lambda d: ["impact", d],
    lambda d: ["compare", d],
    lambda d: ["validate", d],
    lambda d: ["reference", d, ASSETS / "c2t1.json", "--out", d / "r.csv"],
    lambda d: ["chain", d, "--out", d / "s.xml"],
    lambda d: ["sweep-report", d],
], ids=["impact", "compare", "validate", "reference", "chain", "sweep-report"])
def test_a_folder_given_as_an_input_file_is_named_a_folder(tmp_path, capsys, argv):
    with pytest.raises(SystemExit) as exc:
        run_cli(argv(tmp_path))
    assert exc.value.code == ExitCode.INPUT
    err = capsys.readouterr().err
    assert "is a directory" in err and str(tmp_path) in err and "Traceback" not in err


@pytest.mark.slow
def test_shipped_names_resolve_outside_a_clone(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert run_cli(["impact", "assets/head_neck.xml", "--duration", "0.001", "--json"]) == ExitCode.OK
    assert run_cli(["impact", "head_neck.xml", "--duration", "0.001", "--json"]) == ExitCode.OK
    assert run_cli(["export-joint", "c7t1.xml", "--out", "j.json"]) == ExitCode.OK
    assert run_cli(["scene", "c7t1_paper.json", "--out", "p.xml"]) == ExitCode.OK
    assert build_parser().parse_args(["validate", "c7t1_physiological.json"]).joint.is_file()
    assert run_cli(["compare", "c7t1.xml", "--loads", "mjjoint/data/loads_ramp.csv", "--json"]) in (0, 1)


def test_a_file_of_the_users_wins_over_a_shipped_name(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "head_neck.xml").write_text("<mujoco/>")
    assert run_cli(["impact", "head_neck.xml", "--duration", "0.001"]) == ExitCode.INPUT
    assert "not an mjjoint scene" in capsys.readouterr().err


def test_an_unknown_name_is_still_no_such_file(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert run_cli(["compare", "nope.xml"]) == ExitCode.INPUT
    assert "nope.xml" in capsys.readouterr().err


def _chain_warnings(change) -> list[str]:
    import copy
    import json
    import warnings

    from mjjoint.scene.chain import parse_chain

    desc = copy.deepcopy(json.loads((ASSETS / "c2t1.json").read_text()))
    change(desc)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            parse_chain(desc)
        except Exception:  # the warnings before the error are what is checked
            pass
    return [str(w.message) for w in caught if "unknown key" in str(w.message)]


def test_a_levels_typo_is_warned_once_with_its_level():
    assert _chain_warnings(lambda d: d["levels"][0].update(slak=True)) == [
        "field 'levels[0].slak': unknown key, ignored; did you mean 'slack'?"]


@pytest.mark.parametrize("typo, meant", [("levles", "levels"), ("slak", "slack")])
def test_a_top_level_typo_is_warned_with_the_key_meant(typo, meant):
    def change(d):
        d[typo] = d.pop(meant) if meant in d else True

    assert _chain_warnings(change) == [f"field '{typo}': unknown key, ignored; did you mean '{meant}'?"]


def test_a_sweeps_bad_value_is_quoted_as_the_user_wrote_it():
    from mjjoint.errors import InputError
    from mjjoint.sweep.spec import parse_spec

    with pytest.raises(InputError) as info:
        parse_spec({"parameters": [{"op": "load_scale", "values": [0.5, 1.0, 1.5]},
                                   {"op": "facet_angle", "values": [-22.0, "steep"]}]})
    assert info.value.field == "parameters[1].values" and info.value.got == "steep"


def test_progress_without_a_terminal_is_a_line_every_few_seconds(capsys, monkeypatch):
    import mjjoint.output.progress as progress

    clock = iter([0.0, 1.0, 6.0, 7.0, 12.5, 18.0])
    monkeypatch.setattr(progress.time, "monotonic", lambda: next(clock))
    with progress.progress_bar(100, "impact") as done:
        for k in (10, 60, 70, 87.345, 100.0):  # a float: items done and a part of the next (an integrator's rows)
            done(k)
    assert capsys.readouterr().err.splitlines() == ["mjjoint: impact: 60/100 (60 %), 6 s",
                                                    "mjjoint: impact: 87.3/100 (87 %), 12 s",
                                                    "mjjoint: impact: 100/100 (100 %), 18 s"]


_BOM = "\ufeff"


def _with_bom(tmp_path, source, name):
    path = tmp_path / name
    path.write_text(_BOM + source.read_text(encoding="utf-8"), encoding="utf-8")
    return path


def test_every_table_reader_reads_a_file_saved_with_a_bom(tmp_path):
    """Excel and Notepad save UTF-8 with a byte-order mark: every reader of a user's table or description reads it
    as the same file without one."""
    from mjjoint.impact.pulse import read_pulse
    from mjjoint.impact.report import NBDL_PULSE
    from mjjoint.ligament.records import read_records
    from mjjoint.model.loads import read_loads
    from mjjoint.resources import data_path
    from mjjoint_reference.formats.io import read_json
    from mjjoint_reference.formats.pulse import read_pulse as reference_read_pulse

    loads = data_path("loads_ramp.csv")
    np = pytest.importorskip("numpy")
    np.testing.assert_array_equal(read_loads(_with_bom(tmp_path, loads, "l.csv"))[0], read_loads(loads)[0])
    pulse = data_path(NBDL_PULSE)
    np.testing.assert_array_equal(read_pulse(_with_bom(tmp_path, pulse, "p.csv")).ax, read_pulse(pulse).ax)
    np.testing.assert_array_equal(reference_read_pulse(_with_bom(tmp_path, pulse, "q.csv")).ax,
                                  reference_read_pulse(pulse).ax)
    joint = data_path("c7t1_paper.json")
    assert read_json(str(_with_bom(tmp_path, joint, "j.json")), "joint") == read_json(str(joint), "joint")
    records = tmp_path / "r.csv"
    records.write_text("test,t,x,F\n" + "".join(f"a,{k * 0.01},{k * 0.001},{k * 0.5}\n" for k in range(12)))
    assert [r.F.tolist() for r in read_records(_with_bom(tmp_path, records, "rb.csv"))] == \
        [r.F.tolist() for r in read_records(records)]


@pytest.mark.skipif(__import__("sys").platform != "linux", reason="/proc is Linux's")
def test_fit_writes_its_figure_where_the_user_says(tmp_path, capsys):
    records = tmp_path / "ALL.csv"
    rows = [f"a,{k * 0.01:.2f},{k * 0.002:.4f},{2.4 + 489 * k * 0.002 + 18218 * (k * 0.002) ** 2:.4f}"
            for k in range(25)]
    records.write_text("# units: lb-in-s\ntest,t,x,F\n" + "\n".join(rows) + "\n")
    figure = tmp_path / "figs" / "all.png"
    figure.parent.mkdir()
    assert run_cli(["fit", records, "--out-figure", figure]) == ExitCode.OK
    assert figure.is_file() and not (tmp_path / "ALL_fit.png").exists()
    assert run_cli(["fit", records, "--out-figure", "/proc/all.png"]) == ExitCode.INPUT
    assert "--out-figure" in capsys.readouterr().err


@pytest.mark.parametrize("duration", ["5", "nan", "-1", "0"])
def test_a_duration_outside_the_pulse_is_refused_the_same_way_by_impact_and_reference(tmp_path, capsys, monkeypatch,
                                                                                      duration):
    import mjjoint.cli.reference

    _no_impact_run(monkeypatch)
    monkeypatch.setattr(mjjoint.cli.reference, "solve_head_neck", lambda *a, **k: pytest.fail("ran"))
    messages = []
    pulse = ASSETS.parent / "mjjoint" / "data" / "neck" / "nbdl_15g" / "pulse_t1_mean.csv"
    for argv in (["impact", HEAD_NECK, "--pulse", pulse],
                 ["reference", "--dynamic", "--pulse", pulse, ASSETS / "head_neck.json", "--out", tmp_path / "r.csv"]):
        assert run_cli([*argv, f"--duration={duration}"]) == ExitCode.INPUT
        messages.append(capsys.readouterr().err.split("field '--duration'")[1])
    assert messages[0] == messages[1] and "[0.0005, 0.299] s" in messages[0]


def test_a_pulse_in_ms_labelled_s_is_noticed_and_a_duration_before_its_second_row_refused(tmp_path, capsys):
    from mjjoint.impact.report import NBDL_PULSE
    from mjjoint.resources import data_path

    text = data_path(NBDL_PULSE).read_text(encoding="utf-8")
    pulse = tmp_path / "seconds.csv"
    pulse.write_text(text.replace("t=ms", "t=s"), encoding="utf-8")
    code = run_cli(["impact", ASSETS / "head_neck.xml", "--pulse", pulse, "--duration", "0.05", "--out",
                    tmp_path / "out"])
    err = capsys.readouterr().err
    assert code == ExitCode.INPUT and "Traceback" not in err
    assert "lasts 299 s" in err and "implausibly long" in err and "'t=ms'" in err
    assert "--duration" in err and "[0.5, 299] s" in err  # the second row is at 0.5 s: one row is no history
    assert not (tmp_path / "out").exists()


def test_sweep_onto_a_file_that_is_not_parquet_is_refused(tmp_path, capsys):
    from mjjoint.resources import data_path

    out = tmp_path / "all.csv"
    out.write_text("t,F13,F23,M3\n0,0,0,0\n", encoding="utf-8")
    code = run_cli(["sweep", data_path("study_chapter5.toml"), "--out", out])
    err = capsys.readouterr().err
    assert code == ExitCode.INPUT and "Traceback" not in err and "not a Parquet file" in err
    assert out.read_text(encoding="utf-8") == "t,F13,F23,M3\n0,0,0,0\n"
