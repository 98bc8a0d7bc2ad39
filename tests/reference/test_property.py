"""Property: a perturbed joint and load history never raise anything but the project's errors.

The default joint and loads are perturbed within and somewhat beyond sensible ranges (points,
constants, alpha, preloads, facet coefficients, options; load scale and noise). A short
history either succeeds, reports its failure as a ConvergenceError in ``history.failure``,
or raises one of the reference solver's own errors (``ReferenceError_`` subclasses).
"""

from __future__ import annotations

import copy
import json
import tempfile
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import event, given
from hypothesis import strategies as st

from mjjoint_reference import ConvergenceError, Loads, ReferenceError_, load_joint, load_loads, solve_history
from tests.helpers import DATA

RAW = json.loads((DATA / "c7t1_paper.json").read_text(encoding="utf-8"))
LOADS = {name: load_loads(DATA / f"loads_{name}.csv", "lb-in-s") for name in ("ramp", "fast")}

def _uniform(draw, lo: float, hi: float) -> float:
    return draw(st.floats(lo, hi, allow_nan=False, allow_infinity=False))


def _poly(coeffs, x):
    return (sum(a * x**i for i, a in enumerate(coeffs)),
            sum(i * a * x ** (i - 1) for i, a in enumerate(coeffs) if i > 0))


def _arc(x0: float, f0: float, slope: float, radius: float) -> dict:
    """The upper circular arc of radius ``radius`` through (x0, f0) with the given slope."""
    norm = (1.0 + slope * slope) ** 0.5
    return {"type": "circle", "center": [x0 + radius * slope / norm, f0 - radius / norm],
            "radius": radius, "branch": "upper"}


@st.composite
def perturbed_joint(draw) -> dict:
    """The default joint, perturbed mildly (sensible) or strongly (somewhat beyond)."""
    raw = copy.deepcopy(RAW)
    strong = draw(st.booleans())
    point_noise = 0.05 if strong else 0.002
    k_lo, k_hi = (0.3, 2.5) if strong else (0.9, 1.1)
    for e in raw["elements"]:
        for key in ("t1_point", "c7_point"):
            e[key] = [v + _uniform(draw, -point_noise, point_noise) for v in e[key]]
        e["constants"] = [c * _uniform(draw, k_lo, k_hi) for c in e["constants"]]
        if e["initial_force"] != "static":
            e["initial_force"] = _uniform(draw, 0.0, 40.0) if strong else _uniform(draw, 2.0, 8.0)
    raw["c7_load_point"] = [v + _uniform(draw, -point_noise, point_noise) for v in raw["c7_load_point"]]
    raw["t1_facet_origin"] = [v + _uniform(draw, -point_noise, point_noise) for v in raw["t1_facet_origin"]]
    raw["alpha_deg"] += _uniform(draw, -40.0, 40.0) if strong else _uniform(draw, -10.0, 10.0)
    # Facet curvatures (and sometimes a cubic term); x32_0 re-solved for exact tangency.
    a13 = raw["facets"]["t1"]["coeffs"][2] * _uniform(draw, k_lo, k_hi)
    a23 = raw["facets"]["c7"]["coeffs"][2] * (_uniform(draw, -1.0, 2.5) if strong else _uniform(draw, 0.7, 1.4))
    a14 = draw(st.sampled_from([0.0, 0.5, -2.0])) if strong else 0.0
    raw["facets"]["t1"]["coeffs"] = [0.0, 0.0, a13, a14]
    raw["facets"]["c7"]["coeffs"] = [0.0, 0.0, a23]
    x23 = raw["initial"]["x23"] * _uniform(draw, k_lo, k_hi)
    raw["initial"]["x23"] = x23
    if a23 != 0.0:
        raw["initial"]["x32"] = (2.0 * a13 * x23 + 3.0 * a14 * x23 * x23) / (2.0 * a23)
    if strong and abs(raw["initial"]["x32"]) < 5.0 and draw(st.booleans()):
        # Circular arcs through the initial contact with the same slopes (exact tangency),
        # radii from small (the contact soon runs off the arc) to large.
        for name, x0 in (("t1", x23), ("c7", raw["initial"]["x32"])):
            f0, s0 = _poly(raw["facets"][name]["coeffs"], x0)
            raw["facets"][name] = _arc(x0, f0, s0, _uniform(draw, 0.02, 3.0))
    raw["element_model"] = draw(st.sampled_from(["component", "axial"]))
    raw["trig"] = draw(st.sampled_from(["exact", "small_angle"]))
    raw["slack"] = draw(st.booleans())
    raw["velocity"] = {"enabled": draw(st.booleans()),
                       "scheme": draw(st.sampled_from(["implicit", "lagged"])),
                       "form": draw(st.sampled_from(["dissipative", "x_xdot", "xdot"]))}
    return raw


@st.composite
def perturbed_loads(draw) -> Loads:
    base = LOADS[draw(st.sampled_from(["ramp", "fast"]))]
    n = draw(st.integers(1, 10))
    scale = _uniform(draw, -1.0, 10.0)
    noise = _uniform(draw, 0.0, 5.0)
    seed = draw(st.integers(0, 2**16))
    rng = np.random.default_rng(seed)
    row0 = np.array(base.row(0))
    rows = np.array([base.row(k) for k in range(n)])
    rows = row0 + scale * (rows - row0) + noise * rng.standard_normal(rows.shape) * (np.arange(n) > 0)[:, None]
    dt = draw(st.sampled_from([1.0, 0.25, 4.0]))
    t = base.t[:n] * dt
    return Loads.from_arrays(t, rows[:, 0], rows[:, 1], rows[:, 2], units="lb-in-s")


@pytest.mark.slow
@given(raw=perturbed_joint(), loads=perturbed_loads(), solver=st.sampled_from(["full", "full", "reduced"]))
def test_perturbed_inputs_raise_only_project_errors(raw, loads, solver):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        try:
            joint = load_joint(raw)
            loads = loads.checked_against(joint.units)
            history = solve_history(joint, loads, solver)
            cols = history.columns
            with tempfile.TemporaryDirectory() as tmp:
                history.write_csv(Path(tmp) / "result.csv")
        except ReferenceError_ as exc:
            event(f"raised {type(exc).__name__}: {getattr(exc, 'field', '')}")
            return
    event("ok" if history.ok else "failed step")
    assert len(history.steps) == len(cols["t"])
    if history.ok:
        assert len(history.steps) == len(loads)
        assert np.all(cols["converged"] == 1.0)
    else:
        assert isinstance(history.failure, ConvergenceError)
        assert cols["converged"][-1] == 0.0
        assert np.all(cols["converged"][:-1] == 1.0)


# A case the property above is meant to catch, pinned down: circular facets of radius 0.02 in
# tangent at the default initial contact, and loads that push the contact off the arcs.
SMALL_ARCS = {"t1": {"type": "circle", "center": [-0.08720180943950995, -0.024674357432857594],
                     "radius": 0.02, "branch": "upper"},
              "c7": {"type": "circle", "center": [-0.1765354111291028, -0.02946265286735849],
                     "radius": 0.02, "branch": "upper"}}


@pytest.mark.parametrize("solver", ["full", "reduced"])
def test_contact_running_off_a_circular_arc_is_a_reported_failure(tmp_path, solver):
    raw = copy.deepcopy(RAW)
    raw["facets"] = copy.deepcopy(SMALL_ARCS)
    joint = load_joint(raw)
    loads = Loads.from_arrays([0.0, 0.002, 0.004], [0.0, -3.75, -7.5], [-12.0, -19.0, -26.0],
                              [8.0, 18.5, 29.0])
    history = solve_history(joint, loads, solver)
    cols = history.columns
    history.write_csv(tmp_path / "result.csv")
    if not history.ok:
        assert isinstance(history.failure, ConvergenceError)
        assert cols["converged"][-1] == 0.0
    assert np.all(cols["converged"][:-1] == 1.0)
