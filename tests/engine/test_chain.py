"""The engine for chains of vertebrae (issue 5; docs/CHAIN.md §7).

* ``assets/c2t1.xml`` is what ``assets/c2t1.json`` generates, byte for byte; stock MuJoCo
  steps it without warnings; exporting it gives back the description in float64;
* a one-level chain reproduces the single C7–T1 joint (``assets/c7t1.xml``) in the engine;
* on the default chain with circular-arc facets the engine (quasi-static) and the
  reference agree per level to ≤ 1e-6 relative, and every vertebra's equilibrium,
  recomputed from the engine's table, closes (loads at the top and on an intermediate
  vertebra);
* the other element model, the contact facet and dynamic runs work on chains;
* ``mjjoint chain`` turns bad descriptions into exit status 2 with the message;
  ``mjjoint compare``/``run`` print the per-level table and write the per-level figure.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path

import mujoco
import numpy as np
import pytest

from mjjoint import units
from mjjoint.check.compare import compare
from mjjoint.cli.app import main
from mjjoint.engine.quasistatic import solve_history
from mjjoint.engine.scene import Scene
from mjjoint.paper.numbers import section_5_1_loads
from mjjoint.resources import CHAIN_DEFAULT, DEFAULT_JOINT, SCENE_CHAIN, data_path, scene_path
from mjjoint.scene.assets import write_chain_asset
from mjjoint.scene.chain import (
    osculating_chain,
    parse_chain,
    top_loads,
    write_chain_scene,
)
from mjjoint.scene.configure import Options
from mjjoint.scene.export import export_chain
from mjjoint_reference import load_loads
from mjjoint_reference.chain.chain_description import parse_chain as reference_chain
from mjjoint_reference.chain.chain_loads import ChainLoads
from mjjoint_reference.chain.chain_stack import stacked_chain
from tests.helpers import ROOT
from tests.reference.test_chain import _equilibrium_defects
from tests.same_meaning import assert_same_file, assert_same_text

_RAW = load_loads(data_path("loads_ramp.csv"))
RAMP = units.loads(np.column_stack([_RAW.t, _RAW.F13, _RAW.F23, _RAW.M3]), "lb-in-s", "N-m-s")
SHORT = RAMP[::10]
DESCRIPTION = json.loads(scene_path(CHAIN_DEFAULT).read_text())
LOADS0 = np.array(section_5_1_loads())


def _chain_loads(table: np.ndarray, n: int) -> np.ndarray:
    """A single joint's load table on the top vertebra of a chain of ``n`` levels."""
    return np.column_stack([table[:, 0], np.zeros((len(table), 3 * (n - 1))), table[:, 1:]])


def _scene(obj: dict, path: Path, levels: int | None = None) -> Path:
    obj = copy.deepcopy(obj)
    if levels is not None:
        obj["vertebrae"], obj["levels"] = obj["vertebrae"][:levels + 1], obj["levels"][:levels]
    chain = parse_chain(obj)
    write_chain_scene(chain, path, top_loads(len(chain.levels), LOADS0))
    return path


@pytest.mark.versions
def test_shipped_chain_regenerates(tmp_path):
    assert_same_file(write_chain_asset(tmp_path), scene_path(SCENE_CHAIN))


def test_shipped_chain_steps_in_stock_mujoco_without_warnings():
    m = mujoco.MjModel.from_xml_path(str(scene_path(SCENE_CHAIN)))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    for _ in range(1000):
        mujoco.mj_step(m, d)
    assert all(w.number == 0 for w in d.warning) and np.all(np.isfinite(d.qpos))


def test_export_reproduces_the_description():
    a = parse_chain(DESCRIPTION)
    b = parse_chain(export_chain(mujoco.MjModel.from_xml_path(str(scene_path(SCENE_CHAIN)))))
    assert (a.vertebrae, a.level_names) == (b.vertebrae, b.level_names)
    for ja, jb, fa, fb in zip(a.levels, b.levels, a.frames, b.frames, strict=True):
        assert (ja.alpha, ja.t1_facet, ja.c7_facet, ja.x23, ja.x32, fa[1]) == \
            (jb.alpha, jb.t1_facet, jb.c7_facet, jb.x23, jb.x32, fb[1])
        np.testing.assert_allclose(fa[0], fb[0], rtol=0, atol=1e-17)
        np.testing.assert_allclose(ja.c7_load_point, jb.c7_load_point, rtol=0, atol=1e-17)
        for ea, eb in zip(ja.elements, jb.elements, strict=True):
            assert (ea.id, ea.name, ea.kind, ea.constants, ea.initial_force) == \
                (eb.id, eb.name, eb.kind, eb.constants, eb.initial_force)
            np.testing.assert_allclose(ea.c7_point, eb.c7_point, rtol=0, atol=1e-17)
            np.testing.assert_array_equal(ea.t1_point, eb.t1_point)


@pytest.mark.parametrize("element_model", ["component", "axial"])
def test_one_level_chain_is_the_single_joint(element_model, tmp_path):
    joint = json.loads(data_path(DEFAULT_JOINT).read_text())
    path = _scene(stacked_chain(joint, ["T1", "C7"]), tmp_path / "one.xml")
    options = Options(element_model, True, "dissipative", False)
    single, chain = Scene(str(ROOT / "assets" / "c7t1.xml"), options=options), Scene(str(path), options=options)
    s = solve_history(single, SHORT).columns
    c = solve_history(chain, _chain_loads(SHORT, 1)).columns
    compared = [k for k in s if f"L1.{k}" in c]
    assert {"gamma", "x23", "x32", "F8", "M2", "f3_x", "f7_mag", "O3_x"} <= set(compared)
    for k in compared:
        scale = max(np.abs(s[k]).max(), 1e-300)
        assert np.abs(c[f"L1.{k}"] - s[k]).max() <= 1e-12 * scale, k


def test_circular_chain_engine_and_reference_agree_per_level_and_balance(tmp_path):
    path = _scene(osculating_chain(DESCRIPTION), tmp_path / "circle.xml")
    n = len(DESCRIPTION["levels"])
    loads = _chain_loads(SHORT, n)
    loads[:, 1 + 3 * 2:4 + 3 * 2] = [0.0, -2.0, 0.1]  # a load on C5 too (constant, so t = 0 holds it)
    result = compare(str(path), loads)
    assert result.passed
    assert len([q for q in result.quantities if q.startswith("L6.")]) == 9
    assert max(q["max_rel"] for q in result.quantities.values()) <= 1e-6
    assert result.quantities["L1.gamma"]["bound"] == 1e-6
    chain = reference_chain(export_chain(Scene(str(path)).model))
    values = loads[:, 1:].reshape(len(loads), n, 3)
    df, dm = _equilibrium_defects(chain, result.engine, ChainLoads(loads[:, 0], values))
    assert df < 1e-9 and dm < 1e-9
    assert all(0.5 < result.engine[f"L{k}.gamma_deg"][-1] < 1.5 for k in range(1, n + 1))


@pytest.mark.parametrize("facet", ["equality", "contact"])
def test_two_level_chain_axial_and_contact(facet, tmp_path):
    path = _scene(osculating_chain(DESCRIPTION), tmp_path / "two.xml", levels=2)
    result = compare(str(path), _chain_loads(SHORT, 2), facet=facet,
                     options=Options("axial", True, "dissipative", True))
    assert result.passed and max(q["max_rel"] for q in result.quantities.values()) <= 1e-6
    if facet == "contact":
        assert result.engine["facet_open"].max() == 0.0


@pytest.mark.slow
def test_two_level_chain_dynamic_follows_the_reference(tmp_path):
    """Dynamic run of two massive vertebrae against the massless reference on the ramp: rotations,
    contact points and element forces within 1 %. The ramp's load rate jumps at t = 0 and the two
    masses ring (F8 up to ≈ 4.4 % of its range at 2 ms, vertebra positions ≈ 1 %), as the single
    joint does less (≈ 1.5 %); from 30 ms on F8 is within 0.2 %."""
    path = _scene(osculating_chain(DESCRIPTION), tmp_path / "two.xml", levels=2)
    result = compare(str(path), _chain_loads(RAMP, 2), mode="dynamic", integrator="Euler", timestep=1e-5,
                     against="quasistatic")
    assert not result.settings["unstable"]
    for name, q in result.quantities.items():
        if not name.endswith("F8"):
            assert q["max_rel"] <= (2e-2 if name.startswith("V") else 1e-2), (name, q)
    for k in (1, 2):
        ref = result.reference[f"L{k}.F8"]
        assert np.abs(result.engine[f"L{k}.F8"] - ref)[15:].max() <= 2e-3 * np.ptp(ref)


def test_default_chain_cli_compare_prints_the_level_table(tmp_path, capsys):
    loads = tmp_path / "short.csv"
    rows = "\n".join(",".join(repr(float(v)) for v in r) for r in SHORT[:4])
    loads.write_text("# units: N-m-s\nt,F13,F23,M3\n" + rows)
    path = _scene(DESCRIPTION, tmp_path / "c2t1.xml", levels=3)
    assert main(["compare", str(path), "--loads", str(loads)]) == 0
    out = capsys.readouterr().out
    assert "chain of 3 levels" in out and "C6-C7" in out and "every bound holds" in out


@pytest.mark.slow
def test_run_on_a_chain_writes_the_level_rotations(tmp_path, capsys):
    loads = tmp_path / "short.csv"
    loads.write_text("t,F13,F23,M3,C7.F13,C7.F23,C7.M3\n" + "\n".join(
        ",".join(repr(float(v)) for v in [*r, 0.0, -1.0, 0.05]) for r in SHORT[:4]))
    path = _scene(osculating_chain(DESCRIPTION), tmp_path / "two.xml", levels=2)
    out = tmp_path / "run"
    assert main(["run", str(path), "--loads", str(loads), "--out", str(out)]) == 0
    assert (out / "rotation_levels.png").stat().st_size > 1000
    header = (out / "engine.csv").read_text().splitlines()
    names = next(line for line in header if not line.startswith("#")).split(",")
    assert {"L1.gamma", "L2.F8", "V2.theta", "C7.M3"} <= set(names)
    assert "C6-C7" in capsys.readouterr().out


@pytest.mark.versions
def test_mjjoint_chain_writes_the_scene(tmp_path, capsys):
    out = tmp_path / "c2t1.xml"
    assert main(["chain", str(scene_path(CHAIN_DEFAULT)), "--out", str(out)]) == 0
    assert_same_text(out.read_text().split("-->", 1)[1], scene_path(SCENE_CHAIN).read_text().split("-->", 1)[1])
    assert "6 levels" in capsys.readouterr().out


def _write(tmp_path: Path, change) -> Path:
    obj = copy.deepcopy(DESCRIPTION)
    change(obj)
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(obj))
    return path


@pytest.mark.parametrize(("change", "words"), [
    (lambda o: o["levels"][2].update(inferior="C7"), "levels[2].inferior"),
    (lambda o: o["levels"][3]["facets"].pop("t1"), "vertebra 'C5'"),
    (lambda o: o["levels"][4].update(superior="C6"), "loop"),
    (lambda o: o["vertebrae"].append({"name": "C7"}), "loop"),
    (lambda o: o["levels"][1]["initial"].update(reference="explicit"), "levels[1]."),
])
def test_bad_descriptions_exit_2_with_the_message(tmp_path, capsys, change, words):
    assert main(["chain", str(_write(tmp_path, change)), "--out", str(tmp_path / "x.xml")]) == 2
    assert words in capsys.readouterr().err
    assert not (tmp_path / "x.xml").exists()
