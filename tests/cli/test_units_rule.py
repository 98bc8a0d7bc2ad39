"""The one units rule (``mjjoint.units.read_in``, MODEL.md §11) on every command that reads loads or records:
the same history stated in lb-in-s and in N-m-s gives the same result; a file that states nothing is read in
the units of what it is used with, with a notice.

The SI files are written with the exact factors typed here (1 lbf = 4.4482216152605 N, 1 in = 0.0254 m), not
through :mod:`mjjoint.units`, so the conversion is checked against an independent statement of it.
"""

from __future__ import annotations

import json

import mujoco
import numpy as np
import pyarrow.parquet as pq
import pytest

from mjjoint.ligament.records import Record, write_records
from tests.helpers import ASSETS, CIRCLE, DATA, run_cli

LBF, INCH = 4.4482216152605, 0.0254
ROWS = 7
_RAMP = np.loadtxt(DATA / "loads_ramp.csv", delimiter=",", comments="#", skiprows=3)[:ROWS]


def _write(path, units: str | None, table: np.ndarray) -> str:
    head = "" if units is None else f"# units: {units}\n"
    path.write_text(head + "t,F13,F23,M3\n" + "\n".join(",".join(repr(float(v)) for v in r) for r in table) + "\n")
    return str(path)


def _si(table: np.ndarray) -> np.ndarray:
    out = table.copy()
    out[:, 1:3] *= LBF
    out[:, 3] *= LBF * INCH
    return out


@pytest.fixture
def both(tmp_path):
    """The first rows of the shipped ramp, once stated in lb-in-s and once in N-m-s."""
    return _write(tmp_path / "us.csv", "lb-in-s", _RAMP), _write(tmp_path / "si.csv", "N-m-s", _si(_RAMP))


def _csv(path) -> dict[str, np.ndarray]:
    lines = [ln for ln in open(path, encoding="utf-8") if not ln.startswith("#")]
    names = lines[0].strip().split(",")
    data = np.loadtxt(lines[1:], delimiter=",", ndmin=2)
    return {n: data[:, k] for k, n in enumerate(names)}


#: The hazard's growth rate is an eigenvalue of a nearly singular pencil: it moves by ≈ 4e-7 relative when the
#: loads move by a rounding error (measured), so it is held to 1e-6; every other column to 1e-9.
_LOOSER = {"growth_rate": 1e-6, "amplification": 1e-6}


def _same(a: dict, b: dict, skip=("wall_s",)) -> None:
    assert a.keys() == b.keys()
    for name in a:
        if name not in skip:
            np.testing.assert_allclose(a[name], b[name], rtol=_LOOSER.get(name, 1e-9), atol=1e-12, err_msg=name)


def test_reference(tmp_path, both, capsys):
    out = [tmp_path / "us_r.csv", tmp_path / "si_r.csv"]
    for loads, o in zip(both, out, strict=True):
        assert run_cli(["reference", DATA / "c7t1_paper.json", loads, "--out", o]) == 0
    assert "si.csv: converted from N-m-s (stated) to lb-in-s" in capsys.readouterr().err
    _same(_csv(out[0]), _csv(out[1]))


def test_compare(both, capsys):
    results = []
    for loads in both:
        assert run_cli(["compare", CIRCLE, "--loads", loads, "--json"]) == 0
        results.append(json.loads(capsys.readouterr().out))
    us, si = results
    assert us["pass"] and si["pass"] and us["settings"]["steps"] == si["settings"]["steps"] == ROWS
    assert us["quantities"].keys() == si["quantities"].keys()
    assert [n["text"] for n in us["warnings"]] == [n["text"] for n in si["warnings"]] and us["warnings"]  # in SI


@pytest.mark.slow  # two full runs with figures and pictures (≈ 9 s)
def test_run(tmp_path, both, capsys):
    outs = [tmp_path / "us", tmp_path / "si"]
    for loads, o in zip(both, outs, strict=True):
        assert run_cli(["run", CIRCLE, "--loads", loads, "--out", o]) == 0
    err = capsys.readouterr().err
    assert "us.csv: converted from lb-in-s (stated) to N-m-s (the scene's units)" in err
    for name in ("engine.csv", "reference.csv"):
        _same(_csv(outs[0] / name), _csv(outs[1] / name))


def test_chain(tmp_path, both):
    scenes = [tmp_path / "us.xml", tmp_path / "si.xml"]
    for loads, s in zip(both, scenes, strict=True):
        assert run_cli(["chain", ASSETS / "c2t1.json", "--loads", loads, "--out", s]) == 0
    a, b = (mujoco.MjModel.from_xml_path(str(s)) for s in scenes)
    np.testing.assert_allclose(a.numeric("mjjoint_loads0").data, b.numeric("mjjoint_loads0").data, rtol=1e-12)
    np.testing.assert_allclose(a.qpos0, b.qpos0, rtol=1e-12, atol=1e-15)


def test_sweep(tmp_path, both):
    results = []
    for k, loads in enumerate(both):
        spec = tmp_path / f"s{k}.json"
        spec.write_text(json.dumps({"schema": "mjjoint-sweep/1", "name": "u", "loads": loads,
                                    "parameters": [{"name": "s", "op": "load_scale", "values": [0.5, 1.0]}]}))
        out = tmp_path / f"s{k}.parquet"
        assert run_cli(["sweep", spec, "--out", out, "--workers", "1"]) == 0
        results.append(pq.read_table(out).to_pylist())
    for ra, rb in zip(*results, strict=True):
        for key, value in ra.items():
            if key.startswith("out."):
                assert value == pytest.approx(rb[key], rel=1e-9, abs=1e-12), key


def test_sweep_description_units(tmp_path):
    # A description stating N-m-s gets the (lb-in-s) joint converted: its outputs come out in SI.
    results = []
    for k, units in enumerate(("lb-in-s", "N-m-s")):
        spec = tmp_path / f"d{k}.json"
        spec.write_text(json.dumps({"schema": "mjjoint-sweep/1", "name": "d", "units": units,
                                    "loads": _write(tmp_path / "l.csv", "lb-in-s", _RAMP),
                                    "parameters": [{"name": "s", "op": "load_scale", "values": [1.0]}]}))
        out = tmp_path / f"d{k}.parquet"
        assert run_cli(["sweep", spec, "--out", out, "--workers", "1"]) == 0
        results.append(pq.read_table(out).to_pylist()[0])
    assert results[1]["out.peak_F8"] == pytest.approx(results[0]["out.peak_F8"] * LBF, rel=1e-9)
    assert results[1]["out.peak_gamma_deg"] == pytest.approx(results[0]["out.peak_gamma_deg"], rel=1e-9)


@pytest.mark.slow
def test_fit(tmp_path, capsys):
    t = np.linspace(0.0, 0.1, 41)
    x = 0.05 * np.minimum(t, 0.1 - t) / 0.05
    xdot = np.where(t < 0.05, 1.0, -1.0) * 0.05 / 0.05
    F = 5.0 + 900.0 * x + 3e4 * x**2 - 1e5 * x**3 + 40.0 * np.maximum(x, 0.0) * xdot
    us = tmp_path / "us.csv"
    si = tmp_path / "si.csv"
    write_records([Record("1", t, x, F, xdot)], us, xdot=True, units_stated="lb-in-s")
    write_records([Record("1", t, x * INCH, F * LBF, xdot * INCH)], si, xdot=True, units_stated="N-m-s")
    fits = []
    for path in (us, si):
        assert run_cli(["fit", path, "--json"]) == 0
        fits.append(json.loads(capsys.readouterr().out))
    np.testing.assert_allclose(fits[0]["A"], fits[1]["A"], rtol=1e-7)
    np.testing.assert_allclose(fits[0]["A"], [5.0, 900.0, 3e4, -1e5, 40.0], rtol=1e-6)


def test_unstated_units_are_the_users_default_with_a_notice(tmp_path, capsys):
    bare = _write(tmp_path / "bare.csv", None, _RAMP)
    out = [tmp_path / "bare_r.csv", tmp_path / "us_r.csv"]
    assert run_cli(["reference", DATA / "c7t1_paper.json", bare, "--out", out[0]]) == 0
    err = capsys.readouterr().err
    assert "bare.csv: states no units" in err and "read in lb-in-s (the joint file's units)" in err
    assert run_cli(["reference", DATA / "c7t1_paper.json", _write(tmp_path / "us.csv", "lb-in-s", _RAMP),
                    "--out", out[1]]) == 0
    _same(_csv(out[0]), _csv(out[1]))


def test_unknown_stated_units_name_the_file(tmp_path, capsys):
    bad = _write(tmp_path / "mm.csv", "mm-N-s", _RAMP)
    assert run_cli(["compare", CIRCLE, "--loads", bad]) == 2
    err = capsys.readouterr().err
    assert "mm.csv" in err and "# units" in err and "lb-in-s" in err and "Traceback" not in err


@pytest.mark.slow  # two Chapter V studies (≈ 9 s)
def test_paper_study(tmp_path):
    full = np.loadtxt(DATA / "loads_ramp.csv", delimiter=",", comments="#", skiprows=3)
    outs = [tmp_path / "us", tmp_path / "si"]
    for units, table, o in (("lb-in-s", full, outs[0]), ("N-m-s", _si(full), outs[1])):
        o.mkdir()
        assert run_cli(["paper-study", "--loads", _write(o / "loads.csv", units, table), "--out", o]) == 0
    a, b = ((o / "claims.md").read_text().split("\n", 2)[2] for o in outs)
    assert a == b


def test_the_hazard_is_stated_in_si_whatever_the_joints_units(tmp_path, both, capsys):
    # One unit for the hazard figures (damping in N s/m, growth in 1/s): the same line from a joint in
    # lb-in-s and from the same joint in N-m-s.
    from mjjoint import units

    si_joint = tmp_path / "si.json"
    si_joint.write_text(json.dumps(units.joint_dict(json.loads((DATA / "c7t1_paper.json").read_text()), units.SI)))
    lines = []
    for joint, loads in ((DATA / "c7t1_paper.json", both[0]), (si_joint, both[1])):
        assert run_cli(["reference", joint, loads, "--out", tmp_path / "r.csv", "--velocity-form", "x_xdot",
                        "--verbose"]) == 0
        err = capsys.readouterr().err
        lines.append([ln.split("(smallest eigenvalue ")[1].split(";")[0] for ln in err.splitlines()
                      if "damping matrix indefinite" in ln])
    assert lines[0] == lines[1] == ["-1741 N s/m)"]


@pytest.mark.slow  # two corridor-constrained fits (≈ 2.3 s)
def test_fit_corridor_stated_in_either_system(tmp_path, capsys):
    import warnings

    from mjjoint.ligament.fit import IdentifiabilityWarning
    from mjjoint.tools.physiological import ligament_records

    records, bounds, _ = ligament_records("posterior_arch_ligaments")  # SI
    write_records(records, tmp_path / "arch.csv", xdot=True, units_stated="N-m-s")
    corridors = {"N-m-s": (bounds.x, bounds.low, bounds.high),
                 "lb-in-s": (bounds.x / INCH, bounds.low / LBF, bounds.high / LBF)}
    fits = []
    for units, cols in corridors.items():
        path = tmp_path / f"corridor_{units}.csv"
        path.write_text(f"# units: {units}\nx,low,high\n" + "".join(
            f"{float(x)!r},{float(lo)!r},{float(hi)!r}\n" for x, lo, hi in zip(*cols, strict=True)))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", IdentifiabilityWarning)
            assert run_cli(["fit", tmp_path / "arch.csv", "--units", "SI", "--within", path, "--json"]) == 0
        fits.append(json.loads(capsys.readouterr().out))
    assert fits[0]["active_bounds"] == fits[1]["active_bounds"] == 1
    np.testing.assert_allclose(fits[0]["A"][:4], fits[1]["A"][:4], rtol=1e-6)
