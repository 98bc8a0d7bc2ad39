"""``mjjoint sweep-report``: figures, finite-difference sensitivities and Monte Carlo distributions."""

from __future__ import annotations

import csv
import json

import pytest

from mjjoint.errors import InputError
from mjjoint.sweep.report import write_report
from mjjoint.sweep.run import run_sweep
from mjjoint.sweep.spec import parse_spec
from tests.helpers import run_command

pytest.importorskip("matplotlib")

OUTPUTS = {"summary": ["final_gamma_deg", "peak_F8", "min_ligament_margin"]}



@pytest.mark.slow
def test_grid_report_through_the_commands(tmp_path):
    spec = tmp_path / "grid.json"
    spec.write_text(json.dumps({"name": "grid", "outputs": OUTPUTS, "sensitivity": {"step": 0.02}, "parameters": [
        {"name": "alpha", "op": "facet_angle", "values": [-15.0, -22.0, -35.0]},
        {"name": "velocity", "path": "velocity.enabled", "values": [False, True]}]}), encoding="utf-8")
    results = tmp_path / "grid.parquet"
    assert run_command(["sweep", str(spec), "--out", str(results), "--workers", "1"]) == 0
    assert run_command(["sweep-report", str(results)]) == 0
    report = tmp_path / "grid_report"
    for name in OUTPUTS["summary"]:
        assert (report / f"response_{name}.png").stat().st_size > 5000
    rows = list(csv.DictReader(open(report / "sensitivity.csv", encoding="utf-8")))
    assert {r["parameter"] for r in rows} == {"alpha"} and {r["method"] for r in rows} == {"central"}
    gamma = next(r for r in rows if r["output"] == "final_gamma_deg")
    # -22 -> -35 deg: gamma 0.758 -> 0.799 deg (MODEL.md §16): d gamma / d alpha ~ -0.003 deg/deg
    assert -0.005 < float(gamma["derivative"]) < -0.002
    assert not (report / "distributions.png").exists()


@pytest.mark.slow
def test_monte_carlo_distributions(tmp_path):
    spec = parse_spec({"name": "mc", "outputs": OUTPUTS, "combine": {"rule": "latin_hypercube", "samples": 24,
                                                                       "seed": 5},
                       "parameters": [{"op": "load_scale", "distribution": {"kind": "normal", "mean": 1.0,
                                                                             "sd": 0.1}}]})
    results = tmp_path / "mc.parquet"
    run_sweep(spec, results, workers=1, progress=False)
    written, text = write_report(results, tmp_path / "report")
    assert (tmp_path / "report" / "distributions.png") in written
    stats = json.loads((tmp_path / "report" / "summary.json").read_text(encoding="utf-8"))
    assert stats["outputs"]["final_gamma_deg"]["n"] == 24
    assert "0 failed" in text
    with pytest.raises(InputError):
        write_report(tmp_path / "missing.parquet", tmp_path / "x")
