"""Running sweeps: the Parquet records, failures kept, SIGKILL and resume, a Dask cluster."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time

import pyarrow.parquet as pq
import pytest

from mjjoint.errors import InputError
from mjjoint.sweep.run import parts_dir, run_sweep
from mjjoint.sweep.spec import load_spec, parse_spec

GRID = {"name": "grid", "parameters": [
    {"name": "alpha", "op": "facet_angle", "values": [-15.0, -22.0, -35.0]},
    {"name": "scale", "op": "load_scale", "values": [0.5, 1.0]},
    {"name": "velocity", "path": "velocity.enabled", "values": [False, True]}],
    "outputs": {"histories": ["gamma_deg", "F8"]}, "sensitivity": {"step": 0.01}, "run": {"chunk_size": 4}}


@pytest.mark.slow
def test_records_failures_and_reruns(tmp_path):
    spec = parse_spec(GRID | {"parameters": [{"name": "scale", "op": "load_scale", "values": [1.0, 60.0]}]})
    out = tmp_path / "r.parquet"
    done = run_sweep(spec, out, workers=1, progress=False)
    assert (done.cases, done.computed, done.failed) == (5, 5, 1)
    rows = pq.read_table(out).to_pylist()
    bad = [r for r in rows if not r["converged"]]
    assert [r["param.scale"] for r in bad] == [60.0]
    assert "did not converge" in bad[0]["error"] and bad[0]["out.peak_gamma_deg"] is None
    good = next(r for r in rows if r["param.scale"] == 1.0 and r["role"] == "design")
    assert abs(good["out.final_gamma_deg"] - 0.7576) < 1e-3  # MODEL.md §13/§16: -22 deg, dissipative
    assert len(good["hist.gamma_deg"]) == 101 and good["error"] is None
    assert not parts_dir(out).exists()
    again = run_sweep(spec, out, workers=1, progress=False)
    assert (again.computed, again.failed) == (0, 1)
    with pytest.raises(InputError, match="another sweep"):
        run_sweep(parse_spec(GRID), out, workers=1, progress=False)


@pytest.mark.slow
def test_sigkill_and_resume_equals_an_uninterrupted_run(tmp_path):
    spec_path = tmp_path / "slow.json"
    slow = GRID | {"solver": {"kind": "reference", "formulation": "full"}, "run": {"chunk_size": 2},
                   "parameters": GRID["parameters"] + [{"name": "a5", "values": [200.0, 262.0],
                                                        "path": "elements.posterior_longitudinal_ligament."
                                                                "constants[4]"}]}
    spec_path.write_text(json.dumps(slow), encoding="utf-8")
    spec = load_spec(spec_path)
    whole = tmp_path / "whole.parquet"
    run_sweep(spec, whole, workers=2, progress=False)
    out = tmp_path / "killed.parquet"
    code = ("import sys; from mjjoint.sweep.spec import load_spec; from mjjoint.sweep.run import run_sweep; "
            "run_sweep(load_spec(sys.argv[1]), sys.argv[2], workers=1, progress=False)")
    proc = subprocess.Popen([sys.executable, "-c", code, str(spec_path), str(out)])
    parts = parts_dir(out)
    deadline = time.monotonic() + 60
    while len(list(parts.glob("chunk-*.parquet"))) < 3 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.005)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert proc.returncode == -signal.SIGKILL, "the sweep finished before it could be killed"
    assert not out.exists()
    left = len(list(parts.glob("chunk-*.parquet")))
    resumed = run_sweep(spec, out, workers=1, progress=False)
    assert resumed.computed == len(spec.cases) - sum(min(2, len(spec.cases) - 2 * k) for k in range(left))
    assert 0 < resumed.computed < len(spec.cases)
    assert out.read_bytes() == whole.read_bytes()


@pytest.mark.slow
def test_dask_local_cluster_equals_the_local_run(tmp_path):
    distributed = pytest.importorskip("distributed")
    spec = parse_spec(GRID)
    local = tmp_path / "local.parquet"
    run_sweep(spec, local, workers=2, progress=False)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None) as cluster:
        remote = tmp_path / "dask.parquet"
        done = run_sweep(spec, remote, scheduler=cluster.scheduler_address, progress=False)
    assert done.computed == len(spec.cases) == 3 * 2 * 2 + 1 + 4
    assert remote.read_bytes() == local.read_bytes()


def test_engine_sweep_agrees_with_the_reference(tmp_path):
    loads = tmp_path / "short.csv"
    rows = "\n".join(f"{0.002 * k:g},{-0.15 * k:g},{-12 - 0.28 * k:g},{8 + 0.42 * k:g}" for k in range(11))
    loads.write_text(f"# units: lb-in-s\nt,F13,F23,M3\n{rows}\n", encoding="utf-8")
    base = {"loads": str(loads), "parameters": [{"name": "alpha", "op": "facet_angle", "values": [-22.0, -35.0]}],
            "outputs": {"summary": ["final_gamma_deg", "delta_x23", "peak_F8"]}}
    results = {}
    for kind in ("engine", "reference"):
        out = tmp_path / f"{kind}.parquet"
        run_sweep(parse_spec(base | {"solver": {"kind": kind}}), out, workers=1, progress=False)
        results[kind] = pq.read_table(out).to_pylist()
    for e, r in zip(results["engine"], results["reference"], strict=True):
        assert e["converged"] and r["converged"]
        for name in ("out.final_gamma_deg", "out.delta_x23", "out.peak_F8"):
            assert e[name] == pytest.approx(r[name], rel=1e-3), name  # DESIGN.md §5: polynomial facets
