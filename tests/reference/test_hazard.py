"""The velocity-term hazard of MODEL.md §9, as the history reports it.

With the paper's ``x_xdot`` form the damping matrix on (x23, x32) is indefinite at t = 0 on
the default joint (P.L.L. and F7 deflections are negative), and the quasi-static rate
problem has a growing mode; the dissipative form has neither.
"""

from __future__ import annotations

import numpy as np
import pytest

from mjjoint_reference import Loads, load_joint, load_loads, solve_history
from tests.helpers import DATA

JOINTS = {"m22": DATA / "c7t1_paper.json", "m35": DATA / "c7t1_paper_m35.json"}
RAMP = DATA / "loads_ramp.csv"
FAST = DATA / "loads_fast.csv"


def _first_rows(path, n):
    lo = load_loads(path, "lb-in-s")
    return Loads.from_arrays(lo.t[:n], lo.F13[:n], lo.F23[:n], lo.M3[:n])


def test_paper_form_reports_the_hazard():
    joint = load_joint(JOINTS["m22"]).with_options(velocity_form="x_xdot")
    assert joint.element_model == "component"
    h = solve_history(joint, load_loads(RAMP, joint.units))
    assert h.ok, h.failure
    c = h.columns
    # MODEL.md §9: eigenvalues ≈ -9.9 and +0.9; growth 1198 /s (component, -22°).
    assert c["damping_min_eig"][0] == pytest.approx(-9.9, abs=0.1)
    assert c["growth_rate"][0] == pytest.approx(1198.0, rel=0.02)
    assert c["stable"][0] == 0.0
    # The hazard persists into the history (the negative deflections do not go away at once).
    assert np.all(c["damping_min_eig"][:10] < 0.0)
    assert np.all(c["growth_rate"][:10] > 0.0)
    assert np.all(c["stable"][:10] == 0.0)
    # At dt = 2 ms the growing mode is stiff: s·dt > 2, so backward Euler damps it artificially.
    dt = c["t"][1] - c["t"][0]
    assert c["growth_rate"][1] * dt > 2.0
    text = "\n".join(h.warnings)
    assert "damping matrix indefinite" in text
    assert "growing mode" in text
    assert "1198" in text


@pytest.mark.parametrize(("joint", "element_model", "rate"), [
    ("m35", "component", 864.0),
    ("m22", "axial", 880.0),
    ("m35", "axial", 880.0),
])
def test_paper_form_growth_rates_of_the_other_cases(joint, element_model, rate):
    j = load_joint(JOINTS[joint]).with_options(velocity_form="x_xdot", element_model=element_model)
    h = solve_history(j, _first_rows(RAMP, 2))
    c = h.columns
    assert c["damping_min_eig"][0] < 0.0
    assert c["growth_rate"][0] == pytest.approx(rate, rel=0.02)
    assert c["stable"][0] == 0.0


@pytest.mark.parametrize("joint", ["m22", "m35"])
@pytest.mark.parametrize("element_model", ["component", "axial"])
@pytest.mark.parametrize("path", [RAMP, FAST])
def test_dissipative_form_reports_no_hazard(joint, element_model, path):
    j = load_joint(JOINTS[joint]).with_options(element_model=element_model)
    assert j.law_form == "dissipative"
    h = solve_history(j, _first_rows(path, 31))
    assert h.ok, h.failure
    c = h.columns
    assert np.all(c["damping_min_eig"] >= 0.0)
    assert np.all(c["growth_rate"] <= 0.0)
    assert np.all(c["stable"] == 1.0)
    text = "\n".join(h.warnings)
    assert "indefinite" not in text
    assert "growing mode" not in text


def test_no_velocity_term_reports_no_hazard():
    j = load_joint(JOINTS["m22"]).with_options(velocity_enabled=False)
    c = solve_history(j, _first_rows(RAMP, 5)).columns
    assert np.all(c["damping_min_eig"] == 0.0)
    assert np.all(c["growth_rate"] == 0.0)
    assert np.all(c["stable"] == 1.0)
