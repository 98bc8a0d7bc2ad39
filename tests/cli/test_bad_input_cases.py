"""Every case of issue 12's item 4, one test each: the message names the file, the exit status means what it
says (2 bad input, 3 no convergence), nothing is computed before a bad ``--out`` is found, and no traceback,
``np.float64(...)`` or ``MUJOCO_LOG.TXT``."""

from __future__ import annotations

import json
import os
import sys

import numpy as np
import pytest

import mjjoint.cli.compare
import mjjoint.cli.reference
from tests.helpers import ASSETS, CIRCLE, DATA, DEFAULT, run_cli

_BINARY = b"t,F13\xff\xfe,F23,M3\n\x80\x81\n"


def _ramp(tmp_path, rows: int = 5, name: str = "ramp.csv") -> str:
    lines = [ln for ln in (DATA / "loads_ramp.csv").read_text().splitlines() if not ln.startswith("#")]
    path = tmp_path / name
    path.write_text("# units: lb-in-s\n" + "\n".join(lines[:rows + 1]) + "\n")
    return str(path)


def _clean(err: str) -> None:
    assert "Traceback" not in err and "np.float64(" not in err, err


# --- non-UTF-8 text: exit 2 naming the file ---------------------------------------------------------------

@pytest.mark.parametrize("argv, suffix", [
    (lambda f, t: ["compare", CIRCLE, "--loads", f], ".csv"),
    (lambda f, t: ["reference", DATA / "c7t1_paper.json", f, "--out", t / "r.csv"], ".csv"),
    (lambda f, t: ["reference", f, DATA / "loads_ramp.csv", "--out", t / "r.csv"], ".json"),
    (lambda f, t: ["scene", f, "--out", t / "s.xml"], ".json"),
    (lambda f, t: ["chain", f, "--out", t / "s.xml"], ".json"),
    (lambda f, t: ["chain", ASSETS / "c2t1.json", "--loads", f, "--out", t / "s.xml"], ".csv"),
    (lambda f, t: ["compare", f], ".xml"),
    (lambda f, t: ["export-joint", f], ".xml"),
    (lambda f, t: ["sweep", f, "--out", t / "r.parquet"], ".toml"),
    (lambda f, t: ["validate", f], ".json"),
    (lambda f, t: ["fit", f], ".csv"),
    (lambda f, t: ["paper-study", "--loads", f, "--out", t / "ps"], ".csv"),
], ids=["compare-loads", "reference-loads", "reference-joint", "scene", "chain", "chain-loads", "compare-scene",
        "export-joint", "sweep", "validate", "fit", "paper-study"])
def test_non_utf8_input_exits_2_naming_the_file(tmp_path, capsys, argv, suffix):
    bad = tmp_path / f"latin{suffix}"
    bad.write_bytes(_BINARY)
    assert run_cli(argv(str(bad), tmp_path)) == 2
    err = capsys.readouterr().err
    _clean(err)
    assert "latin" + suffix in err and "not UTF-8" in err, err


# --- an --out that cannot be written: exit 2 before any computation ----------------------------------------

def _no_computation(monkeypatch):
    def refuse(*a, **k):
        raise AssertionError("computed before the output was checked")

    monkeypatch.setattr(mjjoint.cli.compare, "compare", refuse)
    monkeypatch.setattr(mjjoint.cli.reference, "solve_history", refuse)


def test_run_out_that_is_an_existing_file(tmp_path, capsys, monkeypatch):
    _no_computation(monkeypatch)
    existing = tmp_path / "results.txt"
    existing.write_text("keep me")
    assert run_cli(["run", CIRCLE, "--out", existing]) == 2
    assert "--out" in capsys.readouterr().err and existing.read_text() == "keep me"


def test_out_under_a_file_where_a_folder_is_expected(tmp_path, capsys, monkeypatch):
    _no_computation(monkeypatch)
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert run_cli(["run", CIRCLE, "--out", blocker / "run"]) == 2
    assert run_cli(["reference", DATA / "c7t1_paper.json", DATA / "loads_ramp.csv", "--out", blocker / "r.csv"]) == 2
    err = capsys.readouterr().err
    assert err.count("--out") == 2 and "is a file" in err


@pytest.mark.skipif(sys.platform != "linux", reason="/proc is Linux's")
def test_out_in_a_folder_that_takes_no_files(capsys, monkeypatch):
    # /proc refuses new files even to root (chmod does not: root writes through it), like an immutable folder.
    _no_computation(monkeypatch)
    assert run_cli(["reference", DATA / "c7t1_paper.json", DATA / "loads_ramp.csv", "--out", "/proc/r.csv"]) == 2
    assert run_cli(["run", CIRCLE, "--out", "/proc/mjjoint_run"]) == 2
    err = capsys.readouterr().err
    assert "can be written" in err and "/proc" in err


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="root writes into read-only folders")
def test_out_in_a_read_only_folder(tmp_path, capsys, monkeypatch):
    _no_computation(monkeypatch)
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        assert run_cli(["reference", DATA / "c7t1_paper.json", DATA / "loads_ramp.csv", "--out", ro / "r.csv"]) == 2
    finally:
        ro.chmod(0o700)
    assert "can be written" in capsys.readouterr().err


# --- extreme loads, one-row and flat histories, row 0 -----------------------------------------------------

def test_extreme_loads_in_the_engine_exit_3(tmp_path, capsys):
    loads = tmp_path / "huge.csv"
    loads.write_text("# units: lb-in-s\nt,F13,F23,M3\n0,0,-12,8\n0.002,1e30,1e30,1e30\n")
    assert run_cli(["compare", DEFAULT, "--loads", loads]) == 3
    err = capsys.readouterr().err
    _clean(err)
    assert "did not converge" in err and "load step 1" in err


@pytest.mark.parametrize("rows", [0, 2], ids=["one row", "flat"])
def test_one_row_or_flat_history_is_no_false_failure(tmp_path, capsys, rows):
    loads = tmp_path / "still.csv"
    loads.write_text("# units: lb-in-s\nt,F13,F23,M3\n0,0,-12,8\n"
                     + "".join(f"{0.002 * (k + 1)},0,-12,8\n" for k in range(rows)))
    assert run_cli(["compare", DEFAULT, "--loads", loads, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["pass"] is True
    assert out["quantities"]["gamma"]["range_floor"] == 1e-6 and out["quantities"]["x23"]["range_floor"] == 1e-9
    assert out["quantities"]["F8"]["range_floor"] == 1e-6


def test_a_real_deviation_on_a_flat_history_still_fails():
    from mjjoint.check.compare import deviation

    flat = np.zeros(3)
    assert deviation(flat + 5e-18, flat, 1e-6)[1] < 1e-10  # rounding noise: no failure
    assert deviation(flat + 1e-7, flat, 1e-6)[1] == pytest.approx(0.1)  # 0.1 µrad against the 1 µrad floor


@pytest.mark.parametrize("command", ["compare", "reference", "scene"])
def test_unusable_row_0_names_the_loads_file_row_0_and_units(tmp_path, capsys, command):
    loads = tmp_path / "zero.csv"
    loads.write_text("t,F13,F23,M3\n0,0,0,0\n0.002,0,-1,1\n")
    argv = {"compare": ["compare", CIRCLE, "--loads", loads],
            "reference": ["reference", DATA / "c7t1_paper.json", loads, "--out", tmp_path / "r.csv"],
            "scene": ["scene", DATA / "c7t1_paper.json", "--loads", loads, "--out", tmp_path / "s.xml"]}[command]
    assert run_cli(argv) == 2
    err = capsys.readouterr().err
    _clean(err)
    line = next(ln for ln in err.splitlines() if "error" in ln)
    units = "lb-in-s" if command == "reference" else "N-m-s"
    assert line.startswith(f"mjjoint: error: {loads}: field 'row 0 (line 2)'") and f"read in {units}" in line, line
    assert "constants" not in line and "disc_anterior" in line
    assert not (tmp_path / "r.csv").exists() and not (tmp_path / "s.xml").exists()


def test_negative_times_name_the_file(tmp_path, capsys):
    loads = tmp_path / "early.csv"
    loads.write_text("# units: lb-in-s\nt,F13,F23,M3\n-0.002,0,-12,8\n0,0,-12,8\n")
    assert run_cli(["reference", DATA / "c7t1_paper.json", loads, "--out", tmp_path / "r.csv"]) == 2
    err = capsys.readouterr().err
    assert f"{loads}: field 't (line 3)'" in err and "times >= 0" in err


def test_a_scene_of_another_mujoco_model_is_named(tmp_path, capsys):
    other = tmp_path / "pendulum.xml"
    other.write_text('<mujoco><worldbody><body><joint type="hinge"/><geom size="0.1"/></body></worldbody></mujoco>')
    for argv in (["compare", other], ["export-joint", other], ["run", other, "--out", tmp_path / "run"]):
        assert run_cli(argv) == 2
        err = capsys.readouterr().err
        assert f"{other}: not an mjjoint scene" in err and "mjjoint scene" in err


# --- a dynamic run that diverges --------------------------------------------------------------------------

@pytest.mark.slow
def test_a_diverging_dynamic_run_exits_3_without_a_mujoco_log(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert run_cli(["compare", DEFAULT, "--loads", _ramp(tmp_path, 8), "--mode", "dynamic",
                    "--timestep", "1e-3"]) == 3
    err = capsys.readouterr().err
    _clean(err)
    assert "the dynamic run diverged after t =" in err and "--timestep" in err
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
