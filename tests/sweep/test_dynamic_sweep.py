"""Engine-dynamic sweeps: the stepping keys of the description, and a chunk's cases against single runs."""

from __future__ import annotations

import pyarrow.parquet as pq
import pytest

from mjjoint import units
from mjjoint.engine.dynamic import EULER_TIMESTEP, run_dynamic
from mjjoint.engine.dynamic_batch import BATCH_INTEGRATORS
from mjjoint.engine.load_table import reserve_load_table
from mjjoint.engine.scene import Scene
from mjjoint.errors import InputError
from mjjoint.resources import data_path
from mjjoint.scene.build import build_spec
from mjjoint.sweep.run import run_sweep
from mjjoint.sweep.spec import DYNAMIC_INTEGRATORS, DYNAMIC_TIMESTEP, MIN_TIMESTEP, parse_spec

DYNAMIC = {"kind": "engine", "formulation": "dynamic"}
SCALE = [{"name": "scale", "op": "load_scale", "values": [1.0]}]


def _spec(solver: dict, **extra) -> object:
    return parse_spec({"solver": solver, "parameters": SCALE} | extra)


def test_stepping_keys_default_to_the_batch_defaults():
    spec = _spec(DYNAMIC)
    assert (spec.timestep, spec.integrator) == (EULER_TIMESTEP, "Euler") == (DYNAMIC_TIMESTEP, DYNAMIC_INTEGRATORS[0])
    assert set(DYNAMIC_INTEGRATORS) == set(BATCH_INTEGRATORS)
    assert (spec.description["solver"]["timestep"], spec.description["solver"]["integrator"]) == (1e-5, "Euler")
    chosen = _spec(DYNAMIC | {"timestep": 5e-5, "integrator": "implicitfast"})
    assert (chosen.timestep, chosen.integrator) == (5e-5, "implicitfast")
    assert chosen.fingerprint != spec.fingerprint  # the stepping is part of what the results depend on
    quasi = _spec({"kind": "engine"})
    assert (quasi.timestep, quasi.integrator) == (None, None)
    assert "timestep" not in quasi.description["solver"]  # other sweeps' fingerprints (and resumes) unchanged


@pytest.mark.parametrize(("solver", "field", "allowed"), [
    ({"kind": "engine", "timestep": 1e-5}, "solver.timestep", "formulation 'dynamic'"),
    ({"kind": "reference", "integrator": "Euler"}, "solver.integrator", "kind 'engine'"),
    (DYNAMIC | {"timestep": 0.0}, "solver.timestep", f"from {MIN_TIMESTEP:g} to the load table's shortest "
                                                     "interval 0.002"),
    (DYNAMIC | {"timestep": 0.01}, "solver.timestep", "shortest interval 0.002"),
    (DYNAMIC | {"timestep": "1e-5"}, "solver.timestep", "a time step in seconds"),
    (DYNAMIC | {"timestep": True}, "solver.timestep", "a time step in seconds"),
    (DYNAMIC | {"integrator": "RK45"}, "solver.integrator", "'Euler', 'implicitfast', 'RK4'"),
])
def test_stepping_keys_are_checked(solver, field, allowed):
    with pytest.raises(InputError) as info:
        _spec(solver)
    assert info.value.field == field and allowed in info.value.allowed


@pytest.mark.slow
@pytest.mark.parametrize(("integrator", "angles"), [("implicitfast", [-22.0, -30.0]), ("RK4", [-30.0])])
def test_a_chunk_of_cases_equals_their_single_runs_bit_for_bit(tmp_path, monkeypatch, integrator, angles):
    """Cases of different geometry (facet angle) and loads in one chunk, at a chosen step and integrator,
    against single ``run_dynamic`` runs: every kept history and output identical. The 60 ms ramp with load
    scales 0.83/1.17 makes the contact slide off the tangent fits (recentred between rows) and the clock lag
    load knots by rounding (both step the same load table there); under RK4 the loads act at
    every stage in both."""
    ramp = data_path("loads_ramp.csv").read_text(encoding="utf-8").splitlines()
    header = [line for line in ramp if line.startswith("#") or line.startswith("t,")]
    table = [line for line in ramp if line and not line.startswith("#") and not line.startswith("t,")]
    loads = tmp_path / "ramp60.csv"
    loads.write_text("\n".join(header + table[:31]) + "\n", encoding="utf-8")
    histories = ["gamma_deg", "x23", "x32", "F8"]
    spec = parse_spec({"loads": str(loads), "solver": DYNAMIC | {"timestep": 5e-5, "integrator": integrator},
                       "parameters": [{"name": "alpha", "op": "facet_angle", "values": angles},
                                      {"name": "scale", "op": "load_scale", "values": [0.83, 1.17]}],
                       "outputs": {"summary": ["peak_F8", "final_gamma_deg", "delta_x32"], "histories": histories},
                       "run": {"chunk_size": 4}})
    out = tmp_path / "dyn.parquet"
    assert run_sweep(spec, out, workers=1, progress=False).failed == 0
    records = {r["case_id"]: r for r in pq.read_table(out).to_pylist()}
    refits = []
    track = Scene.track_tangent_fits
    monkeypatch.setattr(Scene, "track_tangent_fits", lambda self: refits.append(track(self)) or refits[-1])
    convert = {"x23": units.length, "x32": units.length, "F8": units.force}
    for case in spec.cases:
        joint, table = spec.case_inputs(case)
        si = units.loads(table, spec.units, units.SI)
        built = build_spec(units.joint_dict(joint, units.SI), tuple(si[0, 1:]))
        reserve_load_table(built, 1, len(si))
        scene = Scene(built.compile(), loads0=tuple(si[0, 1:]))
        single = run_dynamic(scene, si, timestep=5e-5, integrator=integrator)
        rec = records[case.case_id]
        for name in histories:
            want = single.columns[name]
            want = convert[name](want, units.SI, spec.units) if name in convert else want
            assert rec[f"hist.{name}"] == list(want), (case.case_id, name)  # bit for bit
        f8 = convert["F8"](single.columns["F8"], units.SI, spec.units)
        assert rec["out.peak_F8"] == f8.max() and rec["out.final_gamma_deg"] == single.columns["gamma_deg"][-1]
    assert any(refits)  # the tangent fits were recentred on the way
    assert len({records[c.case_id]["out.final_gamma_deg"] for c in spec.cases}) == len(spec.cases)  # they differ
