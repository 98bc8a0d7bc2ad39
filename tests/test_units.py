"""Tests of mjjoint.units (MODEL.md §10 factors, §11 joint schema)."""

from __future__ import annotations

import copy
import json
import math

import numpy as np
import pytest

from mjjoint import units
from mjjoint.errors import InputError
from tests.helpers import DATA

JOINTS = ["c7t1_paper.json", "c7t1_paper_m35.json"]


def _load(name):
    return json.loads((DATA / name).read_text())


def _assert_same_tree(a, b, rtol):
    """Equal structure; numbers equal to ``rtol``; everything else identical."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and a.keys() == b.keys()
        for k in a:
            _assert_same_tree(a[k], b[k], rtol)
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b)
        for x, y in zip(a, b, strict=True):
            _assert_same_tree(x, y, rtol)
    elif isinstance(a, (int, float)) and not isinstance(a, bool):
        assert isinstance(b, (int, float)) and not isinstance(b, bool)
        assert b == pytest.approx(a, rel=rtol, abs=0)
    else:
        assert a == b


class TestFactors:
    def test_exact_base_factors(self):
        assert units.LBF_TO_N == 4.4482216152605
        assert units.IN_TO_M == 0.0254
        assert units.MOMENT_TO_SI == pytest.approx(4.4482216152605 * 0.0254, rel=1e-16)

    def test_model_table_factors(self):
        # MODEL.md §10 table (printed to 7 significant digits)
        f = units.law_constant_factors("x_xdot", "lb-in-s", "N-m-s")
        for got, want in zip(f, (4.448222, 175.1268, 6894.757, 271447.1, 6894.757), strict=True):
            assert got == pytest.approx(want, rel=5e-7)
        assert units.law_constant_factors("xdot", "lb-in-s", "N-m-s")[4] == pytest.approx(175.1268, rel=5e-7)
        assert units.law_constant_factors("dissipative", "lb-in-s", "N-m-s") == f
        assert units.moment(1.0, "lb-in-s", "N-m-s") == pytest.approx(0.1129848, rel=5e-7)
        assert units.stiffness(1.0, "lb-in-s", "N-m-s") == pytest.approx(175.1268, rel=5e-7)

    def test_scalar_helpers(self):
        assert units.length(1.0, "lb-in-s", "N-m-s") == 0.0254
        assert units.force(1.0, "lb-in-s", "N-m-s") == 4.4482216152605
        assert units.velocity(2.0, "lb-in-s", "N-m-s") == pytest.approx(0.0508, rel=1e-15)
        assert units.length(0.0254, "N-m-s", "lb-in-s") == pytest.approx(1.0, rel=1e-15)
        assert units.force(3.0, "N-m-s", "N-m-s") == 3.0
        assert units.length([1.0, 2.0], "lb-in-s", "N-m-s") == pytest.approx([0.0254, 0.0508], rel=1e-15)
        arr = units.length(np.array([1.0, -2.0]), "lb-in-s", "N-m-s")
        assert isinstance(arr, np.ndarray)
        np.testing.assert_allclose(arr, [0.0254, -0.0508], rtol=1e-15)

    @pytest.mark.parametrize("fe, le", [(1, 0), (0, 1), (1, 1), (1, -1), (1, -2), (1, -3), (2, -1)])
    def test_factor_round_trip(self, fe, le):
        there = units.factor(fe, le, "lb-in-s", "N-m-s")
        back = units.factor(fe, le, "N-m-s", "lb-in-s")
        assert there * back == pytest.approx(1.0, rel=1e-15)
        assert there == pytest.approx(4.4482216152605**fe * 0.0254**le, rel=1e-15)

    @pytest.mark.parametrize("bad", ["SI", "lb-in", None, 3, "n-m-s"])
    def test_bad_units(self, bad):
        with pytest.raises(InputError, match=r"field 'to_units'.*lb-in-s"):
            units.length(1.0, "lb-in-s", bad)
        with pytest.raises(ValueError):
            units.check_units(bad)


class TestLawConstants:
    PLL = (7.57, 1181.0, 25909.0, -209831.0, 262.0)

    @pytest.mark.parametrize("form", ["dissipative", "x_xdot", "xdot", "off"])
    def test_round_trip(self, form):
        si = units.law_constants(self.PLL, form=form, from_units="lb-in-s", to_units="N-m-s")
        back = units.law_constants(si, form=form, from_units="N-m-s", to_units="lb-in-s")
        np.testing.assert_allclose(back, self.PLL, rtol=1e-15)

    @pytest.mark.parametrize("form", ["x_xdot", "xdot"])
    def test_force_is_invariant(self, form):
        # the same physical state gives the same physical force in both systems
        x_in, v_in = 0.03, -0.7
        c = self.PLL
        si = units.law_constants(c, form=form, from_units="lb-in-s", to_units="N-m-s")
        vel_in = c[4] * (x_in * v_in if form == "x_xdot" else v_in)
        p_in = c[0] + c[1] * x_in + c[2] * x_in**2 + c[3] * x_in**3 + vel_in
        x, v = x_in * 0.0254, v_in * 0.0254
        vel_si = si[4] * (x * v if form == "x_xdot" else v)
        p_si = si[0] + si[1] * x + si[2] * x**2 + si[3] * x**3 + vel_si
        assert p_si == pytest.approx(p_in * 4.4482216152605, rel=1e-13)

    def test_a5_dimension_depends_on_form(self):
        a = units.law_constants([0, 0, 0, 0, 1.0], form="x_xdot", from_units="lb-in-s", to_units="N-m-s")
        b = units.law_constants([0, 0, 0, 0, 1.0], form="xdot", from_units="lb-in-s", to_units="N-m-s")
        assert a[4] / b[4] == pytest.approx(1 / 0.0254, rel=1e-15)

    @pytest.mark.parametrize("bad", [[1, 2, 3, 4], [1, 2, 3, 4, 5, 6]])
    def test_bad_constants(self, bad):
        with pytest.raises(InputError, match="field 'constants'"):
            units.law_constants(bad, form="x_xdot", from_units="lb-in-s", to_units="N-m-s")

    def test_bad_form(self):
        with pytest.raises(InputError, match="field 'form'"):
            units.law_constants(self.PLL, form="viscous", from_units="lb-in-s", to_units="N-m-s")


class TestFacetsAndLoads:
    def test_polynomial_curve_is_the_same_curve(self):
        coeffs = [0.013, -0.25, -0.6, 0.4]  # y = a1 + a2 x + a3 x² + a4 x³ (in)
        si = units.facet_coeffs(coeffs, "lb-in-s", "N-m-s")
        # a_i scales by 0.0254^(2-i)
        np.testing.assert_allclose(si, [c * 0.0254 ** (1 - k) for k, c in enumerate(coeffs)], rtol=1e-15)
        x_in = np.linspace(-0.5, 0.5, 11)
        y_in = np.polyval(coeffs[::-1], x_in)
        y_si = np.polyval(si[::-1], x_in * 0.0254)
        np.testing.assert_allclose(y_si, y_in * 0.0254, rtol=1e-13, atol=1e-18)
        back = units.facet_coeffs(si, "N-m-s", "lb-in-s")
        np.testing.assert_allclose(back, coeffs, rtol=1e-15)

    def test_loads(self):
        table = [[0.0, 0.0, -12.0, 8.0], [0.1, 3.0, -15.0, 20.0]]
        si = units.loads(table, "lb-in-s", "N-m-s")
        np.testing.assert_allclose(si[:, 0], [0.0, 0.1], rtol=0)
        np.testing.assert_allclose(si[:, 1:3], np.array(table)[:, 1:3] * 4.4482216152605, rtol=1e-15)
        np.testing.assert_allclose(si[:, 3], np.array(table)[:, 3] * 4.4482216152605 * 0.0254, rtol=1e-15)
        np.testing.assert_allclose(units.loads(si, "N-m-s", "lb-in-s"), table, rtol=1e-15)
        with pytest.raises(InputError, match="field 'loads'"):
            units.loads([[0.0, 1.0, 2.0]], "lb-in-s", "N-m-s")


class TestJointDict:
    @pytest.mark.parametrize("name", JOINTS)
    def test_round_trip(self, name):
        joint = _load(name)
        original = copy.deepcopy(joint)
        si = units.joint_dict(joint, "N-m-s")
        assert joint == original  # input untouched
        assert si["units"] == "N-m-s"
        back = units.joint_dict(si, "lb-in-s")
        assert back["units"] == "lb-in-s"
        _assert_same_tree(original, back, rtol=1e-15)

    def test_fields_converted(self):
        joint = _load("c7t1_paper.json")
        si = units.joint_dict(joint, "N-m-s")
        m = 0.0254
        np.testing.assert_allclose(si["t1_facet_origin"], np.array(joint["t1_facet_origin"]) * m, rtol=1e-15)
        np.testing.assert_allclose(si["c7_load_point"], np.array(joint["c7_load_point"]) * m, rtol=1e-15)
        for side in ("t1", "c7"):
            a = joint["facets"][side]["coeffs"]
            np.testing.assert_allclose(si["facets"][side]["coeffs"],
                                       [a[0] * m, a[1], a[2] / m], rtol=1e-15)
        assert si["initial"]["x23"] == pytest.approx(joint["initial"]["x23"] * m, rel=1e-15)
        assert si["initial"]["x32"] == pytest.approx(joint["initial"]["x32"] * m, rel=1e-15)
        assert si["initial"]["gamma"] == joint["initial"]["gamma"]
        assert si["initial"]["reference"] == "section_5_1"
        assert si["alpha_deg"] == joint["alpha_deg"]
        assert si["velocity"] == joint["velocity"]
        assert si["element_model"] == joint["element_model"]
        assert si["calibration"] == joint["calibration"]  # informative keys copied as they are
        lb = 4.4482216152605
        for e_in, e_si in zip(joint["elements"], si["elements"], strict=True):
            np.testing.assert_allclose(e_si["t1_point"], np.array(e_in["t1_point"]) * m, rtol=1e-15)
            np.testing.assert_allclose(e_si["c7_point"], np.array(e_in["c7_point"]) * m, rtol=1e-15)
            c = e_in["constants"]
            # the file's velocity form is dissipative (x·ẋ): A5 in lb·s/in²
            want = [c[0] * lb, c[1] * lb / m, c[2] * lb / m**2, c[3] * lb / m**3, c[4] * lb / m**2]
            np.testing.assert_allclose(e_si["constants"], want, rtol=1e-14)
            if e_in["initial_force"] == "static":
                assert e_si["initial_force"] == "static"
            else:
                assert e_si["initial_force"] == pytest.approx(e_in["initial_force"] * lb, rel=1e-15)
            assert e_si["kind"] == e_in["kind"] and e_si["name"] == e_in["name"]

    def test_circle_facet_and_explicit_references(self):
        joint = _load("c7t1_paper.json")
        joint["facets"]["c7"] = {"type": "circle", "center": [0.1, 1.7], "radius": 2.0, "branch": "lower"}
        joint["velocity"]["form"] = "xdot"
        joint["initial"]["reference"] = "explicit"
        joint["elements"][0]["reference"] = {"I": [0.17, -0.06]}
        joint["elements"][1]["reference"] = {"d0": [0.001, -0.002]}
        joint["elements"][2]["reference"] = {"L0": 0.14}
        joint["elements"][3]["reference"] = "zero_deflection"
        joint["elements"][4]["component_signs"] = [-1, 1]
        si = units.joint_dict(joint, "N-m-s")
        m = 0.0254
        circ = si["facets"]["c7"]
        # a point on the circle in inches maps onto the converted circle
        th = 0.3
        p_in = np.array([0.1 + 2.0 * math.cos(th), 1.7 + 2.0 * math.sin(th)])
        assert np.hypot(*(p_in * m - np.array(circ["center"]))) == pytest.approx(circ["radius"], rel=1e-14)
        assert circ["radius"] == pytest.approx(2.0 * m, rel=1e-15) and circ["branch"] == "lower"
        els = si["elements"]
        np.testing.assert_allclose(els[0]["reference"]["I"], [0.17 * m, -0.06 * m], rtol=1e-15)
        np.testing.assert_allclose(els[1]["reference"]["d0"], [0.001 * m, -0.002 * m], rtol=1e-15)
        assert els[2]["reference"]["L0"] == pytest.approx(0.14 * m, rel=1e-15)
        assert els[3]["reference"] == "zero_deflection"
        assert els[4]["component_signs"] == [-1, 1]
        # xdot form: A5 in lb·s/in
        assert els[4]["constants"][4] == pytest.approx(524.0 * 4.4482216152605 / m, rel=1e-14)
        _assert_same_tree(joint, units.joint_dict(si, "lb-in-s"), rtol=1e-15)

    def test_same_units_is_a_copy(self):
        joint = _load("c7t1_paper.json")
        same = units.joint_dict(joint, "lb-in-s")
        _assert_same_tree(joint, same, rtol=0)
        same["elements"][0]["constants"][0] = -1.0
        assert joint["elements"][0]["constants"][0] != -1.0

    def test_errors(self):
        joint = _load("c7t1_paper.json")
        with pytest.raises(InputError, match="field 'to_units'"):
            units.joint_dict(joint, "SI")
        no_units = dict(joint)
        del no_units["units"]
        with pytest.raises(InputError, match="field 'units'"):
            units.joint_dict(no_units, "N-m-s")
        assert units.joint_dict(no_units, "N-m-s", from_units="lb-in-s")["units"] == "N-m-s"
        with pytest.raises(InputError, match="field 'units'"):
            units.joint_dict(joint, "lb-in-s", from_units="N-m-s")
        bad = copy.deepcopy(joint)
        bad["elements"][2]["constants"] = [1.0, 2.0]
        with pytest.raises(InputError, match=r"field 'elements\[2\]\.constants'"):
            units.joint_dict(bad, "N-m-s")
        bad = copy.deepcopy(joint)
        bad["facets"]["t1"]["type"] = "spline"
        with pytest.raises(InputError, match=r"field 'facets\.t1\.type'"):
            units.joint_dict(bad, "N-m-s")
        bad = copy.deepcopy(joint)
        bad["velocity"]["form"] = "viscous"
        with pytest.raises(InputError, match=r"field 'velocity\.form'"):
            units.joint_dict(bad, "N-m-s")
