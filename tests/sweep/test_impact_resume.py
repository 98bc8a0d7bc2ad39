"""An impact sweep runs through the sweeps' one runner: chunks, part files, resume, another sweep refused."""

from __future__ import annotations

import json

import pyarrow.parquet as pq
import pytest

import mjjoint.sweep.impact_run as impact_run
from mjjoint.errors import InputError
from mjjoint.resources import scene_path
from mjjoint.sweep.impact_run import run_impact_sweep
from mjjoint.sweep.impact_spec import SCHEMA, parse_impact_sweep
from mjjoint.sweep.runner import parts_dir

DESCRIPTION = json.loads(scene_path("head_neck.json").read_text())


def _spec(**change):
    return parse_impact_sweep({"schema": SCHEMA, "duration": 0.001, "combine": "zip", "chunk_size": 1,
                               "parameter": [{"name": "pulse.amplitude", "values": [1.0, 0.5]}], **change})


@pytest.mark.slow
def test_an_interrupted_impact_sweep_resumes_with_the_values_of_an_uninterrupted_one(tmp_path, monkeypatch):
    whole_path, whole = run_impact_sweep(_spec(), DESCRIPTION, tmp_path / "whole.parquet")
    out = tmp_path / "resumed.parquet"
    real, calls = impact_run.ImpactSweep.solve, []

    def dies_after_one(self, cases, threads):
        calls.append(1)
        if len(calls) > 1:
            raise KeyboardInterrupt
        return real(self, cases, threads)

    with monkeypatch.context() as mp:
        mp.setattr(impact_run.ImpactSweep, "solve", dies_after_one)
        with pytest.raises(KeyboardInterrupt):
            run_impact_sweep(_spec(), DESCRIPTION, out)
    assert not out.exists() and len(list(parts_dir(out).glob("chunk-*.parquet"))) == 1
    _, resumed = run_impact_sweep(_spec(), DESCRIPTION, out)
    assert not parts_dir(out).exists()
    for a, b in zip(resumed, whole, strict=True):
        assert {k: v for k, v in a.items() if k != "wall_s"} == {k: v for k, v in b.items() if k != "wall_s"}
    assert pq.read_table(out).column_names == pq.read_table(whole_path).column_names


@pytest.mark.slow
def test_another_impact_sweep_is_not_written_over_a_results_file(tmp_path):
    out = tmp_path / "s.parquet"
    run_impact_sweep(_spec(), DESCRIPTION, out)
    with pytest.raises(InputError) as err:
        run_impact_sweep(_spec(duration=0.002), DESCRIPTION, out)
    assert err.value.field == "--out"


@pytest.mark.slow
def test_chunks_shared_out_to_worker_processes_give_the_records_of_one_process(tmp_path):
    """Two chunks on two worker processes (each chunk's case on its own process's thread) against the same sweep in
    this process: every record equal but the stepping's wall time."""
    _, here = run_impact_sweep(_spec(), DESCRIPTION, tmp_path / "here.parquet")
    _, pooled = run_impact_sweep(_spec(), DESCRIPTION, tmp_path / "pooled.parquet", workers=2)
    assert len(pooled) == 2 and pooled[0]["out.head_rotation_peak_deg"] != pooled[1]["out.head_rotation_peak_deg"]
    for a, b in zip(pooled, here, strict=True):
        assert {k: v for k, v in a.items() if k != "wall_s"} == {k: v for k, v in b.items() if k != "wall_s"}
