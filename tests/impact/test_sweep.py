"""Impact sweeps (mjjoint/sweep/impact_run.py, impact_spec.py): the batch's cases against single runs built
independently (the description changed by hand, the scene written by ``mjjoint chain``, ``run_impact``)."""

from __future__ import annotations

import copy
import json
import math
import re

import numpy as np
import pyarrow.parquet as pq
import pytest
import tomllib

from mjjoint.cli.app import main
from mjjoint.engine.scene import Scene
from mjjoint.errors import ExitCode, InputError
from mjjoint.impact.pulse import Pulse, read_pulse
from mjjoint.impact.run import run_impact
from mjjoint.resources import scene_path
from mjjoint.sweep.impact_run import METADATA_KEY, case_record, run_impact_sweep
from mjjoint.sweep.impact_spec import SCHEMA, parse_impact_sweep
from tests.helpers import ROOT

DURATION = 0.01


def _pulse_file(tmp_path):
    """20 ms: x to −12 g, z to 3 g while T1 turns by 0.15 rad (the spline has curvature)."""
    t = np.linspace(0.0, 0.02, 41)
    s = t / 0.02
    rows = "\n".join(f"{a:.6g},{b:.8g},{c:.8g},{d:.8g}" for a, b, c, d in
                     zip(t * 1e3, -12.0 * s, 3.0 * s, 0.15 * s**2 * (3 - 2 * s), strict=True))
    path = tmp_path / "pulse.csv"
    path.write_text(f"# units: t=ms ax=g az=g theta=rad\nt,ax,az,theta\n{rows}\n")
    return path


def _spec(tmp_path) -> dict:
    return {"schema": SCHEMA, "pulse": _pulse_file(tmp_path).name, "duration": DURATION, "combine": "zip",
            "parameter": [{"name": "pulse.amplitude", "values": [1.0, 1.5, 0.6, 1.3]},
                          {"name": "pulse.time_scale", "values": [1.0, 0.8, 1.25, 1.0]},
                          {"name": "tissue.elastic_scale", "values": [1.0, 1.6, 0.7, 1.0]},
                          {"name": "upper_neck.stiffness_scale", "values": [1.0, 2.0, 0.5, 1.0]}]}


def _single(tmp_path, k: int, amplitude: float, time_scale: float, elastic: float, hinge: float) -> dict:
    """The case built by hand: constants and curve scaled, `mjjoint chain`, the pulse scaled, run_impact."""
    desc = copy.deepcopy(json.loads(scene_path("head_neck.json").read_text()))
    for level in desc["levels"]:
        for element in level["elements"]:
            element["constants"][:4] = [c * elastic for c in element["constants"][:4]]
    un = desc["head"]["upper_neck"]
    for key in ("flexion_deg_at_Nm", "extension_deg_at_Nm"):
        un[key] = [[m * hinge, a] for m, a in un[key]]
    (tmp_path / f"case{k}.json").write_text(json.dumps(desc))
    xml = tmp_path / f"case{k}.xml"
    assert main(["chain", str(tmp_path / f"case{k}.json"), "--out", str(xml)]) == ExitCode.OK
    p = read_pulse(tmp_path / "pulse.csv")
    pulse = Pulse(p.t * time_scale, p.ax * amplitude, p.az * amplitude, p.theta * amplitude)
    result = run_impact(Scene(str(xml)), pulse, duration=DURATION)
    return case_record(result, {})


@pytest.mark.slow
def test_sweep_cases_agree_with_single_impact_runs(tmp_path):
    spec = parse_impact_sweep(_spec(tmp_path), tmp_path)
    desc = json.loads(scene_path("head_neck.json").read_text())
    path, records = run_impact_sweep(spec, desc, tmp_path / "sweep.parquet")
    table = pq.read_table(path)
    assert table.num_rows == 4 and json.loads(table.schema.metadata[METADATA_KEY])["schema"] == SCHEMA
    assert table.column("case_id").to_pylist() == [0, 1, 2, 3]  # case 3: case 0's scene, copied; another pulse
    peaks = [r["out.head_rotation_peak_deg"] for r in records]
    assert min(abs(a - b) for i, a in enumerate(peaks) for b in peaks[i + 1:]) > 0.01
    for k, rec in enumerate(records):
        values = [rec[f"param.{p.name}"] for p in spec.parameters]
        single = _single(tmp_path, k, *values)
        assert rec["error"] is None and not rec["diverged"] and rec["steps"] == single["steps"]
        outs = [key for key in single if key.startswith("out.")]
        assert len(outs) > 40 and set(outs) <= set(rec)
        for key in outs:
            if isinstance(single[key], str):
                assert rec[key] == single[key], key
            else:  # measured: identical
                assert math.isclose(rec[key], single[key], rel_tol=1e-12, abs_tol=1e-12), (key, rec[key], single[key])


@pytest.mark.slow
def test_the_sweep_command_writes_one_record_per_case(tmp_path, capsys):
    spec = {"schema": SCHEMA, "duration": 0.002, "combine": "zip", "chunk_size": 1,
            "parameter": [{"name": "pulse.amplitude", "values": [0.5, 1.0]},
                          {"name": "upper_neck.damping", "values": [0.0, 0.4]}]}
    (tmp_path / "spec.json").write_text(json.dumps(spec))
    code = main(["impact", str(scene_path("head_neck.json")), "--sweep", str(tmp_path / "spec.json"), "--out",
                 str(tmp_path / "out"), "--workers", "2"])  # a chunk per worker process
    assert code == ExitCode.OK
    table = pq.read_table(tmp_path / "out" / "impact_sweep.parquet")
    assert table.num_rows == 2
    assert table.column("param.upper_neck.damping").to_pylist() == [0.0, 0.4]
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 4 and "before each case's validity horizon" in lines[0] and "valid_until_ms" in lines[1]
    assert table.column("diverged").to_pylist() == [False, False] and "out.valid_until_s" in table.column_names


@pytest.mark.parametrize("args", [["--workers", "0"], ["--workers", "2", "--no-sweep"]])
def test_workers_are_a_whole_number_of_a_sweep(tmp_path, capsys, args):
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({"schema": SCHEMA, "parameter": [{"name": "pulse.amplitude", "values": [1.0]}]}))
    sweep = [] if "--no-sweep" in args else ["--sweep", str(spec)]
    code = main(["impact", str(scene_path("head_neck.json")), *sweep, "--out", str(tmp_path / "out"), *args[:2]])
    assert code == ExitCode.INPUT and "--workers" in capsys.readouterr().err and not (tmp_path / "out").exists()


@pytest.mark.parametrize(("change", "field"), [
    ({"parameter": [{"name": "pulse.speed", "values": [1.0]}]}, "parameter[0].name"),
    ({"parameter": [{"name": "pulse.amplitude", "values": [0.0]}]}, "parameter[0].values"),
    ({"parameter": [{"name": "upper_neck.damping", "values": [-0.1]}]}, "parameter[0].values"),
    ({"parameter": [{"path": "head.mass_kg", "values": [4.0]}]}, "parameter[0].path"),
    ({"combine": "zip", "parameter": [{"name": "pulse.amplitude", "values": [1.0, 2.0]},
                                      {"name": "pulse.time_scale", "values": [1.0]}]}, "combine"),
    ({"integrator": "RK45"}, "integrator"),
    ({"schema": "eddy-sweep/1"}, "schema"),
    ({"parameter": [{"name": "tissue.elastic_scale", "values": [1.0], "elements": "disc"}]}, "parameter[0].elements"),
])
def test_bad_impact_sweeps_name_the_field(change, field):
    obj = {"schema": SCHEMA, "parameter": [{"name": "pulse.amplitude", "values": [1.0]}], **change}
    with pytest.raises(InputError) as err:
        parse_impact_sweep(obj)
    assert err.value.field == field


def test_the_documented_example_parses_with_its_cases():
    doc = (ROOT / "docs" / "SWEEP.md").read_text(encoding="utf-8")
    (block,) = re.findall(r"```toml impact-sweep\n(.*?)```", doc, flags=re.S)
    spec = parse_impact_sweep(tomllib.loads(block))
    assert len(spec.cases) == 108 and spec.integrator == "RK4" and spec.threads == 1
    assert [p.name for p in spec.parameters] == ["pulse.amplitude", "pulse.time_scale", "tissue.elastic_scale",
                                                 "upper_neck.stiffness_scale", "upper_neck.damping"]


def test_an_element_the_description_lacks_stops_the_sweep(tmp_path):
    spec = parse_impact_sweep({"schema": SCHEMA, "duration": 0.001, "parameter": [
        {"name": "tissue.elastic_scale", "values": [2.0], "elements": ["nuchal_ligament"]}]})
    with pytest.raises(InputError) as err:
        run_impact_sweep(spec, json.loads(scene_path("head_neck.json").read_text()), tmp_path / "s.parquet")
    assert err.value.field == "tissue.elastic_scale.elements" and "nuchal_ligament" in str(err.value)
    assert not (tmp_path / "s.parquet").exists()



def test_a_case_whose_start_is_not_physics_is_recorded_and_the_others_run(tmp_path, monkeypatch):
    """A plain MjjointError from one case's set-up (ImpactCase's "the static start is not physics") is that case's
    recorded error, not the sweep's end."""
    import mjjoint.sweep.impact_run as sweep
    from mjjoint.errors import MjjointError

    real, calls = sweep.ImpactCase, []

    def case(*args, **kw):
        calls.append(1)
        if len(calls) == 1:
            raise MjjointError("impact run: the static start is not physics (stub)")
        return real(*args, **kw)

    monkeypatch.setattr(sweep, "ImpactCase", case)
    spec = parse_impact_sweep({"schema": SCHEMA, "duration": 0.001, "combine": "zip",
                               "parameter": [{"name": "pulse.amplitude", "values": [1.0, 0.5]}]})
    _, records = run_impact_sweep(spec, json.loads(scene_path("head_neck.json").read_text()), tmp_path / "s.parquet")
    assert records[0]["error"] == "MjjointError: impact run: the static start is not physics (stub)"
    assert records[1]["error"] is None and records[1]["steps"] > 0
    assert pq.read_table(tmp_path / "s.parquet").num_rows == 2
