"""`mjjoint reference` and `mjjoint paper-tables`: outputs and exit statuses."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from mjjoint.cli.app import main
from mjjoint.resources import DEFAULT_JOINT, LOADS_FAST, LOADS_RAMP, data_path

JOINT = data_path(DEFAULT_JOINT)


def _rows(path: Path) -> list[dict[str, str]]:
    with open(path) as fh:
        return list(csv.DictReader(line for line in fh if not line.startswith("#")))


@pytest.mark.slow
def test_both_solvers_agree_and_write_both_tables(tmp_path, capsys):
    out = tmp_path / "ramp.csv"
    assert main(["reference", str(JOINT), str(data_path(LOADS_RAMP)), "--out", str(out), "--solver", "both"]) == 0
    full, reduced = _rows(out), _rows(out.with_suffix(".reduced.csv"))
    assert len(full) == len(reduced) == 101
    assert all(r["converged"] == "1" for r in full)
    gamma_f = np.array([float(r["gamma"]) for r in full])
    gamma_r = np.array([float(r["gamma"]) for r in reduced])
    assert np.max(np.abs(gamma_f - gamma_r)) <= 1e-9 * np.ptp(gamma_f)
    assert "agree" in capsys.readouterr().out


def test_options_override_the_file(tmp_path):
    out = tmp_path / "axial.csv"
    args = ["reference", str(JOINT), str(data_path(LOADS_FAST)), "--out", str(out), "--element-model", "axial",
            "--no-velocity", "--slack", "--trig", "small_angle"]
    assert main(args) == 0
    text = out.read_text()
    assert "element_model axial, trig small_angle, velocity off" in text and "slack true" in text
    assert "L3" in _rows(out)[0]  # axial columns


@pytest.mark.slow
def test_disagreement_beyond_tol_exits_1(tmp_path):
    out = tmp_path / "r.csv"
    assert main(["reference", str(JOINT), str(data_path(LOADS_RAMP)), "--out", str(out), "--solver", "both",
                 "--tol", "1e-16"]) == 1


@pytest.mark.parametrize("edit, field", [
    (lambda j: j["elements"][0].update(kind="spring"), "elements[0].kind"),
    (lambda j: j["facets"]["t1"].update(coeffs=[]), "facets.t1.coeffs"),
    (lambda j: j.pop("t1_facet_origin"), "t1_facet_origin"),
])
def test_bad_joint_exits_2_and_writes_nothing(tmp_path, capsys, edit, field):
    joint = json.loads(JOINT.read_text())
    edit(joint)
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(joint))
    out = tmp_path / "r.csv"
    assert main(["reference", str(bad), str(data_path(LOADS_RAMP)), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert str(bad) in err and field in err
    assert not out.exists()


def test_loads_in_other_units_are_converted_with_a_notice(tmp_path, capsys):
    # The one units rule (mjjoint.units.read_in): stated units are converted to the joint's.
    loads = tmp_path / "si.csv"
    loads.write_text("# units: N-m-s\nt,F13,F23,M3\n0,0,-53,0.9\n0.002,0,-54,1\n")
    assert main(["reference", str(JOINT), str(loads), "--out", str(tmp_path / "r.csv")]) == 0
    assert "converted from N-m-s (stated) to lb-in-s" in capsys.readouterr().err


def test_non_convergence_exits_3_and_keeps_the_rows(tmp_path, capsys):
    # The paper's velocity form at dt = 1 ms fails on the default joint (MODEL.md §9).
    t = np.arange(0.0, 0.2001, 0.001)
    table = np.column_stack([t, -75 * t, -12 - 140 * t, 8 + 210 * t])
    loads = tmp_path / "fine.csv"
    loads.write_text("t,F13,F23,M3\n" + "\n".join(",".join(f"{v:.6g}" for v in row) for row in table) + "\n")
    out = tmp_path / "r.csv"
    status = main(["reference", str(JOINT), str(loads), "--out", str(out), "--velocity-form", "x_xdot"])
    assert status == 3
    rows = _rows(out)
    assert rows[-1]["converged"] == "0" and all(r["converged"] == "1" for r in rows[:-1])
    err = capsys.readouterr().err
    assert f"load step {len(rows) - 1}" in err


def test_paper_tables_within_half_a_percent(capsys):
    assert main(["paper-tables"]) == 0
    out = capsys.readouterr().out
    assert out.count(" yes") == 8 and " NO" not in out


def test_convergence_log_records_every_step(tmp_path):
    out, log = tmp_path / "r.csv", tmp_path / "log.json"
    assert main(["reference", str(JOINT), str(data_path(LOADS_FAST)), "--out", str(out),
                 "--convergence-log", str(log)]) == 0
    records = json.loads(log.read_text())
    assert [r["step"] for r in records] == list(range(101))
    for r in records:
        assert r["converged"] and r["iterations"] == len(r["step_rel"]) == len(r["residual_inf"]) - 1
        assert r["step_rel"][-1] < 1e-12 and r["residual_inf"][-1] < 1e-9


def test_unknown_keys_warn_with_the_nearest_known_key(tmp_path, capsys):
    joint = json.loads(JOINT.read_text())
    joint["element_modle"] = "axial"
    joint["velocity"]["from"] = "x_xdot"
    bad = tmp_path / "typo.json"
    bad.write_text(json.dumps(joint))
    assert main(["reference", str(bad), str(data_path(LOADS_FAST)), "--out", str(tmp_path / "r.csv")]) == 0
    err = capsys.readouterr().err
    assert f"{bad}: field 'element_modle': unknown key, ignored; did you mean 'element_model'?" in err
    assert "field 'velocity.from'" in err and "'form'" in err
    assert main(["reference", str(JOINT), str(data_path(LOADS_FAST)), "--out", str(tmp_path / "s.csv")]) == 0
    assert "unknown key" not in capsys.readouterr().err  # description, conventions, calibration: silent


def test_tangency_error_suggests_a_tangent_x32(tmp_path, capsys):
    joint = json.loads(JOINT.read_text())
    joint["facets"]["t1"]["coeffs"] = [0.0, 0.0, -0.8]
    bad = tmp_path / "curv.json"
    bad.write_text(json.dumps(joint))
    assert main(["reference", str(bad), str(data_path(LOADS_FAST)), "--out", str(tmp_path / "r.csv")]) == 2
    err = capsys.readouterr().err
    suggested = float(err.split("x32 = ")[1].split(" satisfies")[0])
    joint["initial"]["x32"] = suggested
    bad.write_text(json.dumps(joint))
    assert main(["reference", str(bad), str(data_path(LOADS_FAST)), "--out", str(tmp_path / "r.csv")]) == 0


def test_output_folder_must_exist(tmp_path, capsys):
    out = tmp_path / "missing" / "r.csv"
    assert main(["reference", str(JOINT), str(data_path(LOADS_FAST)), "--out", str(out)]) == 2
    assert "--out" in capsys.readouterr().err and not out.parent.exists()
