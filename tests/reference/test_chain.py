"""The reference for chains of vertebrae (issue 5; docs/CHAIN.md).

* a one-level chain reproduces the single C7–T1 joint on the ramp;
* every moving vertebra's equilibrium, recomputed from the result table and the
  description alone, closes on a multi-level chain (loads at the top and at an
  intermediate vertebra);
* the analytic block-tridiagonal Jacobian equals complex-step derivatives;
* bad descriptions and loads files raise clear InputErrors;
* the shipped default chain C2–T1 regenerates from the default joint and solves on the ramp.
"""

from __future__ import annotations

import copy
import csv
import json

import numpy as np
import pytest

from mjjoint.resources import CHAIN_DEFAULT, DEFAULT_JOINT, LOADS_RAMP, data_path, scene_path
from mjjoint_reference import InputError, load_joint, load_loads, solve_history
from mjjoint_reference.chain.chain import ChainSystem
from mjjoint_reference.chain.chain_description import load_chain, parse_chain
from mjjoint_reference.chain.chain_history import solve_chain_history
from mjjoint_reference.chain.chain_loads import ChainLoads, load_chain_loads
from mjjoint_reference.chain.chain_model import ChainModel
from mjjoint_reference.chain.chain_stack import cervical_chain, stacked_chain
from mjjoint_reference.quasistatic.history import velocity_input
from tests.same_meaning import assert_same_json

RAW = json.loads(data_path(DEFAULT_JOINT).read_text())
LOADS = load_loads(data_path(LOADS_RAMP), "lb-in-s")
NAMES = ["T1", "C7", "C6", "C5"]


def _chain_dict(n: int, element_model: str = "component") -> dict:
    return stacked_chain({**RAW, "element_model": element_model}, NAMES[:n + 1])


def _cross(a, b) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def _rot(t):
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, -s], [s, c]])


@pytest.mark.parametrize("element_model", ["component", "axial"])
def test_one_level_chain_is_the_single_joint(element_model):
    single = solve_history(load_joint(RAW).with_options(element_model=element_model), LOADS).columns
    chain = parse_chain(_chain_dict(1, element_model))
    history = solve_chain_history(chain, ChainLoads.at_top(LOADS, chain))
    assert history.ok
    cols = history.columns
    compared = [c for c in single if f"L1.{c}" in cols and c not in ("n_branch_viol", "n_tested_viol")]
    assert {"gamma", "x23", "x32", "F8", "C_x", "f3_x", "f7_y", "f8_x", "M2"} <= set(compared)
    for c in compared:
        scale = max(np.abs(single[c]).max(), 1e-12)
        assert np.abs(cols[f"L1.{c}"] - single[c]).max() <= 1e-12 * scale, c


def _equilibrium_defects(chain, cols, loads: ChainLoads):
    """Max relative force and moment defect of every moving vertebra, from the table and the description."""
    K = len(cols["t"])
    n = chain.n_levels
    origins = np.zeros((K, n + 1, 2))
    th = np.zeros((K, n + 1))
    for k in range(1, n + 1):
        origins[:, k] = np.column_stack([cols[f"V{k}.x"], cols[f"V{k}.y"]])
        th[:, k] = cols[f"V{k}.theta"]
    force = np.zeros((K, n + 1, 2))
    moment = np.zeros((K, n + 1))
    scale_f = scale_m = 0.0
    for k, (joint, (rho, eta)) in enumerate(zip(chain.levels, chain.frames, strict=True), start=1):
        for s in range(K):
            G = _rot(th[s, k - 1] + eta)
            origin = origins[s, k - 1] + _rot(th[s, k - 1]) @ np.array(rho)
            H = _rot(th[s, k])
            p = f"L{k}."
            assert cols[p + "gamma"][s] == pytest.approx(th[s, k] - th[s, k - 1] - eta - joint.alpha, abs=1e-12)
            contact = origin + G @ np.array([cols[p + "C_x"][s], cols[p + "C_y"][s]])
            on_superior = origins[s, k] + H @ np.array([cols[p + "x32"][s], cols[p + "y32"][s]])
            assert np.allclose(contact, on_superior, atol=1e-12, rtol=0)
            pairs = [(e.t1_point, e.c7_point, f"f{e.id}") for e in joint.elements]
            for p1, p2, name in pairs:
                f = G @ np.array([cols[p + name + "_x"][s], cols[p + name + "_y"][s]])
                upper, lower = origins[s, k] + H @ np.array(p2), origin + G @ np.array(p1)
                force[s, k] += f
                force[s, k - 1] -= f
                moment[s, k] += _cross(upper, f)
                moment[s, k - 1] -= _cross(lower, f)
                scale_f, scale_m = max(scale_f, abs(f).max()), max(scale_m, abs(_cross(upper, f)))
            f8 = G @ np.array([cols[p + "f8_x"][s], cols[p + "f8_y"][s]])
            force[s, k] += f8
            force[s, k - 1] -= f8
            moment[s, k] += _cross(contact, f8)
            moment[s, k - 1] -= _cross(contact, f8)
            F13, F23, M3 = loads.row(s)[k - 1]
            point = origins[s, k] + H @ np.array(joint.c7_load_point)
            force[s, k] += (F13, F23)
            moment[s, k] += _cross(point, (F13, F23)) + M3
    return np.abs(force[:, 1:]).max() / scale_f, np.abs(moment[:, 1:]).max() / scale_m


@pytest.mark.parametrize("element_model", ["component", "axial"])
def test_every_vertebra_in_equilibrium(element_model, tmp_path):
    chain = parse_chain(_chain_dict(3, element_model))
    path = tmp_path / "loads.csv"
    with open(path, "w", newline="") as fh:  # the ramp at the top and a small couple on C7
        fh.write("# units: lb-in-s\n")
        w = csv.writer(fh)
        w.writerow(["t", "F13", "F23", "M3", "C7.F13", "C7.F23", "C7.M3"])
        for k in range(0, len(LOADS), 10):
            w.writerow([LOADS.t[k], *LOADS.row(k), 0.0, -1.0, 0.5 + 0.02 * k])
    loads = load_chain_loads(path, chain)
    history = solve_chain_history(chain, loads)
    assert history.ok
    out = tmp_path / "result.csv"
    history.write_csv(out)
    lines = [line for line in out.read_text().splitlines() if not line.startswith("#")]
    names, *rows = list(csv.reader(lines))
    cols = dict(zip(names, np.array(rows, dtype=float).T, strict=True))
    assert "C7.M3" in cols and "L3.F8" in cols
    df, dm = _equilibrium_defects(chain, cols, loads)
    assert df < 1e-9 and dm < 1e-9


@pytest.mark.parametrize("element_model", ["component", "axial"])
def test_jacobian_against_complex_step(element_model):
    chain = parse_chain(_chain_dict(3, element_model))
    loads = ChainLoads.at_top(LOADS, chain)
    model = ChainModel(chain, loads.row(0))
    system = ChainSystem(model)
    channels = model.law.a.shape[0]
    _, parts = system.residual(model.q0, velocity_input(chain.physics, channels, loads.t, 0, [], loads.row(0)))
    x_prev = parts["law"]["x"]
    step = velocity_input(chain.physics, channels, loads.t, 5, [x_prev], loads.row(5))
    rng = np.random.default_rng(7)
    q = model.q0 + rng.normal(size=model.q0.shape) * np.array([1e-3, 1e-3, 1e-3, 1e-3, 1e-3, 0.1])
    _, parts = system.residual(q, step)
    J = system.dense_jacobian(parts, step)
    h = 1e-30
    numeric = np.empty_like(J)
    for i in range(q.size):
        dq = np.zeros(q.size, complex)
        dq[i] = 1j * h
        numeric[:, i] = system.residual(q + dq.reshape(q.shape), step)[0].ravel().imag / h
    assert np.abs(J - numeric).max() <= 1e-12 * np.abs(numeric).max()
    # Block tridiagonal: nothing couples vertebrae two apart.
    assert not numeric[:6, 12:].any() and not numeric[12:, :6].any()


@pytest.mark.versions
def test_default_cervical_chain_regenerates_and_solves():
    shipped = json.loads(scene_path(CHAIN_DEFAULT).read_text())
    assert_same_json(json.loads(json.dumps(cervical_chain(RAW))), shipped, CHAIN_DEFAULT)
    chain = load_chain(scene_path(CHAIN_DEFAULT))
    assert chain.vertebrae == ("T1", "C7", "C6", "C5", "C4", "C3", "C2") and chain.n_levels == 6
    loads = ChainLoads.at_top(LOADS, chain)
    history = solve_chain_history(chain, loads)
    assert history.ok
    cols = history.columns
    assert all(0.5 < cols[f"L{k}.gamma_deg"][-1] < 1.5 for k in range(1, 7))
    df, dm = _equilibrium_defects(chain, {c: v[::20] for c, v in cols.items()},
                                  ChainLoads(loads.t[::20], loads.values[::20]))
    assert df < 1e-9 and dm < 1e-9


def _broken(change):
    obj = copy.deepcopy(_chain_dict(3))
    change(obj)
    return obj


def _set(obj, path, value):
    *head, last = path
    for key in head:
        obj = obj[key]
    if value is KeyError:
        del obj[last]
    else:
        obj[last] = value


@pytest.mark.parametrize(("path", "value", "field", "words"), [
    (("levels", 1, "inferior"), "T1", "levels[1].inferior", "must connect"),
    (("levels", 2, "superior"), "C7", "levels[2].superior", "loop"),
    (("vertebrae", 3), {"name": "C7"}, "vertebrae[3]", "loop"),
    (("levels", 1, "superior"), "C5", "levels[1].superior", "skip"),
    (("levels", 1, "inferior"), "C4", "levels[1].inferior", "one of the chain's vertebrae"),
    (("levels", 1, "facets", "t1"), KeyError, "levels[1].facets.t1", "vertebra 'C7'"),
    (("levels", 2, "facets", "c7"), KeyError, "levels[2].facets.c7", "vertebra 'C5'"),
    (("levels", 2), KeyError, "levels", "3 levels"),
    (("vertebrae",), ["T1"], "vertebrae", "at least two"),
    (("levels", 1, "element_model"), "axial", "levels[1].element_model", "chain-wide"),
    (("levels", 0, "trig"), "small_angle", "levels[0].trig", "'exact'"),
    (("levels", 1, "frame"), {"origin": [0.0]}, "levels[1].frame.origin", "two numbers"),
    (("levels", 1, "elements", 0, "constants"), [1, 2], "levels[1].elements[0].constants", "five numbers"),
    (("levels", 1, "units"), "N-m-s", "levels[1].units", "the chain's"),
    (("schema",), "eddy-c7t1-joint/1", "schema", "eddy-chain/1"),
])
def test_bad_descriptions(path, value, field, words):
    with pytest.raises(InputError) as err:
        parse_chain(_broken(lambda obj: _set(obj, path, value)))
    assert err.value.field == field
    assert words in str(err.value)


def test_chain_wide_physics_from_the_top_level():
    obj = _chain_dict(2)
    for level in obj["levels"]:
        del level["element_model"]
    chain = parse_chain({**obj, "element_model": "axial"})
    assert all(j.element_model == "axial" for j in chain.levels)


@pytest.mark.parametrize(("header", "words"), [
    ("t,F13,F23,M3,T1.F13,T1.F23,T1.M3", "'T1' is fixed"),
    ("t,F13,F23,M3,C7.F13,C7.F23", "all three"),
    ("t,F13,F23,M3,C6.F13,C6.F23,C6.M3", "once"),
    ("t,F13,F23,M3,C9.F13,C9.F23,C9.M3", "moving vertebra"),
])
def test_bad_loads_files(tmp_path, header, words):
    chain = parse_chain(_chain_dict(2))
    path = tmp_path / "loads.csv"
    path.write_text(header + "\n" + ",".join(["0"] * len(header.split(","))) + "\n")
    with pytest.raises(InputError, match=words):
        load_chain_loads(path, chain)


def test_single_joint_loads_file_drives_the_top(tmp_path):
    chain = parse_chain(_chain_dict(2))
    loads = load_chain_loads(data_path(LOADS_RAMP), chain)
    assert np.array_equal(loads.values, ChainLoads.at_top(LOADS, chain).values)
