"""Cross-checks of the reference solver against itself (MODEL.md §3, §5a/b, §7, §9, E18).

* the full 31-unknown Newton solver and the reduced six-unknown formulation agree;
* the axial model is rotation invariant and the component model (the paper's) is not;
* small-angle and exact trigonometry agree to O(gamma²);
* the implicit backward-difference history converges at first order as dt → 0
  (dissipative form).

Data come from the package's own copies under ``mjjoint/data``, located from this file.
"""

from __future__ import annotations

import copy
import json
import math

import numpy as np
import pytest

from mjjoint_reference import Loads, compare_histories, load_joint, load_loads, solve_history
from tests.helpers import DATA

JOINTS = {"m22": DATA / "c7t1_paper.json", "m35": DATA / "c7t1_paper_m35.json"}
LOADS = {"ramp": DATA / "loads_ramp.csv", "fast": DATA / "loads_fast.csv"}


def _raw(name: str = "m22") -> dict:
    return json.loads(JOINTS[name].read_text(encoding="utf-8"))


def _rows(loads: Loads, stop: int) -> Loads:
    return Loads.from_arrays(loads.t[:stop], loads.F13[:stop], loads.F23[:stop], loads.M3[:stop])


def _osculating_circle(a: float, x0: float) -> dict:
    """The osculating circle of y = a x² at x0 (a < 0: centre below, upper branch)."""
    s, k = 2.0 * a * x0, 2.0 * a
    w = 1.0 + s * s
    f = a * x0 * x0
    return {"type": "circle", "center": [x0 - s * w / k, f + w / k], "radius": w**1.5 / abs(k),
            "branch": "upper"}


def circle_joint_dict() -> dict:
    raw = _raw()
    x23, x32 = raw["initial"]["x23"], raw["initial"]["x32"]
    raw["facets"] = {"t1": _osculating_circle(raw["facets"]["t1"]["coeffs"][2], x23),
                     "c7": _osculating_circle(raw["facets"]["c7"]["coeffs"][2], x32)}
    return raw


# ---------------------------------------------------------------------------------------------
# 1. Full vs reduced
# ---------------------------------------------------------------------------------------------

# (joint, loads, element_model, trig, slack, velocity): a covering subset of the full grid in
# which every option value appears with every other option's values at least once (pairwise).
CASES = [
    ("m22", "ramp", "component", "exact", False, "dissipative"),
    ("m22", "ramp", "axial", "small_angle", True, "off"),
    ("m22", "fast", "component", "small_angle", True, "dissipative"),
    ("m22", "fast", "axial", "exact", False, "off"),
    ("m35", "ramp", "component", "small_angle", False, "off"),
    ("m35", "fast", "axial", "exact", True, "dissipative"),
    ("m22", "ramp", "axial", "exact", True, "dissipative"),
    ("m22", "fast", "component", "exact", True, "off"),
    ("m22", "ramp", "component", "exact", False, "x_xdot"),
]


def _options(element_model, trig, slack, velocity) -> dict:
    opts = {"element_model": element_model, "trig": trig, "slack": slack}
    if velocity == "off":
        opts["velocity_enabled"] = False
    else:
        opts.update(velocity_enabled=True, velocity_form=velocity)
    return opts


def _assert_agree(full, reduced, tol=1e-9):
    assert full.ok, full.failure
    assert reduced.ok, reduced.failure
    a, b = full.columns, reduced.columns
    assert len(a["t"]) == len(b["t"]) == len(full.loads)
    dev = compare_histories(b, a)
    # Every result column takes part: the per-element and per-contact quantities too.
    for name in ("x23", "y23", "x32", "y32", "gamma", "F8", "F12", "F22", "M2", "O3_x", "C_y",
                 "d3_x", "d7_y", "f5_x", "f6_y", "f8_x", "f8_y", "f4_mag"):
        assert name in dev
    worst = max(dev.items(), key=lambda kv: kv[1][1])
    assert worst[1][1] <= tol, f"full and reduced differ in {worst[0]}: {worst[1]}"
    assert np.array_equal(a["converged"], b["converged"])


@pytest.mark.slow
@pytest.mark.parametrize(("joint", "loads", "element_model", "trig", "slack", "velocity"), CASES)
def test_full_and_reduced_agree(joint, loads, element_model, trig, slack, velocity):
    j = load_joint(JOINTS[joint]).with_options(**_options(element_model, trig, slack, velocity))
    lo = load_loads(LOADS[loads], j.units)
    assert len(lo) == 101
    _assert_agree(solve_history(j, lo, "full"), solve_history(j, lo, "reduced"))


def test_full_grid_is_covered_pairwise():
    """Each option value appears in CASES, and each pair of option values of two factors."""
    factors = list(zip(*[(c[1], c[2], c[3], c[4], "off" if c[5] == "off" else "on") for c in CASES], strict=True))
    for a in range(len(factors)):
        for b in range(a + 1, len(factors)):
            pairs = set(zip(factors[a], factors[b], strict=True))
            assert len(pairs) == len(set(factors[a])) * len(set(factors[b]))


@pytest.mark.parametrize("element_model", ["component", "axial"])
def test_full_and_reduced_agree_on_circular_facets(element_model):
    j = load_joint(circle_joint_dict()).with_options(element_model=element_model)
    lo = _rows(load_loads(LOADS["fast"], j.units), 21)
    _assert_agree(solve_history(j, lo, "full"), solve_history(j, lo, "reduced"))


# ---------------------------------------------------------------------------------------------
# 4. Rotation invariance of the axial model (MODEL.md §5b) and its absence in §5a
# ---------------------------------------------------------------------------------------------

def _rot(theta):
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


def _rotated_joint(raw: dict, theta: float) -> dict:
    """T1 points, the facet origin and alpha turned by theta; C7 points are in the C7 frame."""
    out = copy.deepcopy(raw)
    R = _rot(theta)
    out["alpha_deg"] = raw["alpha_deg"] + math.degrees(theta)
    out["t1_facet_origin"] = [float(v) for v in R @ np.array(raw["t1_facet_origin"])]
    for e in out["elements"]:
        e["t1_point"] = [float(v) for v in R @ np.array(e["t1_point"])]
    return out


def _rotated_loads(lo: Loads, theta: float) -> Loads:
    F = _rot(theta) @ np.vstack([lo.F13, lo.F23])
    return Loads.from_arrays(lo.t, F[0], F[1], lo.M3)


ROTATION_QUANTITIES = ("gamma", "F8", "x23", "x32", "y23", "y32",
                       "f3_mag", "f4_mag", "f5_mag", "f6_mag", "f7_mag")


def _rotation_deviation(element_model: str, theta: float):
    raw = _raw()
    lo = _rows(load_loads(LOADS["ramp"], "lb-in-s"), 21)
    base = solve_history(load_joint(raw).with_options(element_model=element_model), lo)
    turned = solve_history(load_joint(_rotated_joint(raw, theta)).with_options(element_model=element_model),
                           _rotated_loads(lo, theta))
    assert base.ok and turned.ok
    a, b = base.columns, turned.columns
    return {k: float(np.abs(a[k] - b[k]).max() / np.abs(a[k]).max()) for k in ROTATION_QUANTITIES}


@pytest.mark.parametrize("theta", [0.2, -0.3])
def test_axial_model_is_rotation_invariant(theta):
    dev = _rotation_deviation("axial", theta)
    assert max(dev.values()) <= 1e-10, dev


def test_component_model_is_not_rotation_invariant():
    """The paper's per-component law (§5a) depends on the orientation of (x2, y2)."""
    dev = _rotation_deviation("component", 0.2)
    assert dev["F8"] > 1e-2, dev
    assert dev["gamma"] > 1e-3, dev
    assert dev["f7_mag"] > 1e-2, dev


# ---------------------------------------------------------------------------------------------
# 5. Small angle vs exact: O(gamma²)
# ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("element_model", ["component", "axial"])
def test_small_angle_agrees_with_exact_to_second_order(element_model):
    lo = load_loads(LOADS["ramp"], "lb-in-s")
    first, last = np.array(lo.row(0)), np.array(lo.row(len(lo) - 1))
    joint = load_joint(JOINTS["m22"]).with_options(element_model=element_model, velocity_enabled=False)
    diffs, gammas = [], []
    for eps in (0.2, 0.1, 0.05):
        row = first + eps * (last - first)
        two = Loads.from_arrays([0.0, 1.0], [first[0], row[0]], [first[1], row[1]], [first[2], row[2]])
        g = {trig: solve_history(joint.with_options(trig=trig), two).columns["gamma"][-1]
             for trig in ("exact", "small_angle")}
        diffs.append(abs(g["exact"] - g["small_angle"]))
        gammas.append(abs(g["exact"]))
    assert min(diffs) > 0.0
    ratios = [diffs[0] / diffs[1], diffs[1] / diffs[2]]
    assert all(3.3 <= r <= 4.7 for r in ratios), (ratios, diffs)
    # And the difference is of the size of gamma², not merely shrinking.
    assert all(d <= g * g for d, g in zip(diffs, gammas, strict=True)), (diffs, gammas)


# ---------------------------------------------------------------------------------------------
# 6. dt → 0 with the dissipative form (backward difference: first order)
# ---------------------------------------------------------------------------------------------

def _ramp(n: int) -> Loads:
    """loads_ramp.csv (linear in t: (0, -12, 8) → (-15, -40, 50) over 0.2 s) with n steps."""
    t = np.linspace(0.0, 0.2, n + 1)
    s = t / 0.2
    return Loads.from_arrays(t, -15.0 * s, -12.0 - 28.0 * s, 8.0 + 42.0 * s)


def test_constructed_ramp_is_the_data_file():
    lo, ref = _ramp(100), load_loads(LOADS["ramp"], "lb-in-s")
    for name in ("t", "F13", "F23", "M3"):
        np.testing.assert_allclose(getattr(lo, name), getattr(ref, name), rtol=0, atol=1e-12)


@pytest.mark.slow
@pytest.mark.parametrize("element_model", ["component", "axial"])
def test_ramp_converges_at_first_order_in_dt(element_model):
    joint = load_joint(JOINTS["m22"]).with_options(element_model=element_model)
    assert joint.law_form == "dissipative"
    runs = []
    for n in (100, 200, 400):
        h = solve_history(joint, _ramp(n))
        assert h.ok, h.failure
        cols = h.columns
        stride = n // 100
        np.testing.assert_allclose(cols["t"][::stride], _ramp(100).t, atol=1e-15)
        runs.append(cols)
    # Common times in the second half of the ramp: the start-up layer (the static state has
    # zero deflection velocity, the ramp does not) is pre-asymptotic at dt = 2 ms.
    late = _ramp(100).t >= 0.1 - 1e-12
    for name in ("gamma", "x23", "x32"):
        c = [r[name][:: len(r["t"]) // 100][late] for r in runs]
        change = [np.abs(c[0] - c[1]).max(), np.abs(c[1] - c[2]).max()]
        assert change[1] > 0.0
        ratio = change[0] / change[1]
        assert 1.8 <= ratio <= 2.2, (name, change, ratio)
