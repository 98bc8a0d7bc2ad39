"""Tests of mjjoint.law.tissue (Eq 2.1, MODEL.md §5, §5c) and mjjoint.law.constants (§10).

Expected numbers come from MODEL.md's tables (§5, §5c, §10) and the paper's
tables, never from this package's own output.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from mjjoint import units
from mjjoint.errors import InputError
from mjjoint.law import constants as K
from mjjoint.law.tissue import (
    VELOCITY_FORMS,
    RisingBranch,
    TissueLaw,
    TissueLawSet,
    check_constants,
    evaluate,
    invert_static,
    rising_branch,
    slack_rule,
    slack_threshold,
)
from tests.helpers import DATA

# MODEL.md §5c / §10 (lb, in, s)
DISC = (1.4288, -82.5037, 56413.6201, -145972.1075, 262.0)
ALL = (2.44, 489.0, 18218.0, -24731.0, 239.0)
PLL = (7.57, 1181.0, 25909.0, -209831.0, 262.0)
ARCH = (15.14, 2362.0, 51818.0, -419662.0, 524.0)
# (constants, branch lo, hi, P(lo), P(hi), printed decimals of lo, hi, P(lo), P(hi))
BRANCH_TABLE = {
    "disc": (DISC, 0.000733, 0.2569, 1.3986, 1228.5, (6, 4, 4, 1)),
    "ALL": (ALL, -0.01307, 0.5042, -0.78, 1710.0, (5, 4, 2, 0)),
    "PLL": (PLL, -0.01859, 0.1009, -4.08, 175.0, (5, 4, 2, 1)),
    "arch": (ARCH, -0.01859, 0.1009, -8.17, 349.9, (5, 4, 2, 1)),
}
SLACK_ROOTS = {"ALL": -0.006654, "PLL": -0.007846, "arch": -0.007846}  # MODEL.md §5, 6 decimals
KIND = {"disc": "compression", "ALL": "tension", "PLL": "tension", "arch": "tension"}


def _poly(c, x):
    """Eq 2.1's polynomial, written out term by term (independent of the module)."""
    return c[0] + c[1] * x + c[2] * x**2 + c[3] * x**3


def _dpoly(c, x):
    return c[1] + 2 * c[2] * x + 3 * c[3] * x**2


def _half_ulp_tol(decimals):
    return 0.5 * 10.0 ** (-decimals) * (1 + 1e-9)


# --------------------------------------------------------------------------- constants

class TestPaperConstants:
    def test_default_set_matches_model_table(self):
        pc = K.paper_constants()
        for got, want in [(pc.disc, DISC), (pc.ALL, ALL), (pc.PLL, PLL), (pc.arch, ARCH)]:
            np.testing.assert_allclose(got, want, rtol=1e-12, atol=0)

    def test_default_set_matches_shipped_joint(self):
        joint = json.loads((DATA / "c7t1_paper.json").read_text())
        by_id = K.paper_constants().by_element_id()
        for elem in joint["elements"]:
            np.testing.assert_allclose(by_id[elem["id"]], elem["constants"], rtol=1e-14)

    def test_disc_rule_from_table_4_2(self):
        # §5.1: Table 4.2 (7.52, -434.23, 296913.79, -768274.25) x 0.38 / 2; A5 = 262 unscaled.
        lumbar = (7.52, -434.23, 296913.79, -768274.25)
        np.testing.assert_allclose(K.TABLE_4_2, lumbar, rtol=0)
        np.testing.assert_allclose(K.disc_constants()[:4], [v * 0.19 for v in lumbar], rtol=1e-14)
        assert K.disc_constants()[4] == 262.0
        # E13 alternative: A5 scaled as well gives 49.78
        assert K.disc_constants(scale_a5=True)[4] == pytest.approx(49.78, rel=1e-12)

    def test_arch_is_twice_pll_all_five(self):
        pc = K.paper_constants()
        np.testing.assert_allclose(pc.arch, [2 * v for v in pc.PLL], rtol=0)

    def test_table_4_1_per_test(self):
        # The OCR text of Table 4.1 (paper p. 4.1).
        assert K.TABLE_4_1[184].constants == (2.37, 541.91, 17791.86, -22947.06, 176.01)
        assert K.TABLE_4_1[185].constants == (2.51, 437.51, 18645.61, -26515.03, 303.44)
        assert K.TABLE_4_1[173].constants == (7.94, 1209.3, 30350.37, -219646.08, 190.76)
        assert K.TABLE_4_1[175].constants == (7.20, 1153.68, 21468.22, -200416.12, 335.34)
        assert {t.ligament for t in (K.TABLE_4_1[184], K.TABLE_4_1[185])} == {"ALL"}
        assert {t.ligament for t in (K.TABLE_4_1[173], K.TABLE_4_1[175])} == {"PLL"}

    def test_a1_averages_are_means(self):
        # MODEL.md §10 / E12: A1 = 2.44 and 7.57 are the means of the two tests
        assert K.ligament_constants("ALL")[0] == pytest.approx((2.37 + 2.51) / 2, rel=1e-14)
        assert K.ligament_constants("PLL")[0] == pytest.approx((7.94 + 7.20) / 2, rel=1e-14)

    def test_printed_averages_are_truncated_means_except_e12(self):
        # E12: truncated means everywhere except P.L.L. A4 (-210031.1 vs -209831), A5 (263.05 vs 262)
        for lig in K.LIGAMENTS:
            mean = K.ligament_constants(lig, "mean")
            printed = K.TABLE_4_1_AVERAGES[lig]
            for k in range(1, 5):
                if lig == "PLL" and k in (3, 4):
                    continue
                assert math.trunc(mean[k]) == printed[k], (lig, k)
        mean = K.ligament_constants("PLL", "mean")
        assert mean[3] == pytest.approx(-210031.1, abs=1e-6)
        assert mean[4] == pytest.approx(263.05, abs=1e-9)

    def test_appendix_c_rates_one_per_ligament_and_rate(self):
        # "four tests, one for each ligament and at each loading rate" (1.0 and 0.5 in/s)
        for lig, tests in (("ALL", (184, 185)), ("PLL", (173, 175))):
            rates = sorted(K.TABLE_4_1[t].rate for t in tests)
            np.testing.assert_allclose(rates, [0.5, 1.0], rtol=1e-12, err_msg=lig)

    def test_per_test_sets(self):
        sets = K.per_test_constant_sets()
        assert len(sets) == 4
        for s in sets:
            np.testing.assert_allclose(s.arch, [2 * v for v in s.PLL], rtol=0)
            assert s.disc[4] == s.PLL[4]  # disc borrows the P.L.L. A5
            np.testing.assert_allclose(s.disc[:4], DISC[:4], rtol=1e-12)
        picked = {(s.ALL[0], s.PLL[0]) for s in sets}
        assert picked == {(2.37, 7.94), (2.37, 7.20), (2.51, 7.94), (2.51, 7.20)}

    def test_si_constants_via_units(self):
        si = K.paper_constants(units="N-m-s")
        f = units.law_constant_factors("x_xdot", "lb-in-s", "N-m-s")
        np.testing.assert_allclose(si.PLL, [a * b for a, b in zip(PLL, f, strict=True)], rtol=1e-15)
        # A1 in N, A2 in N/m (MODEL.md §10 factors)
        assert si.PLL[0] == pytest.approx(7.57 * 4.448222, rel=1e-6)
        assert si.PLL[1] == pytest.approx(1181 * 175.1268, rel=1e-6)

    @pytest.mark.parametrize("bad", [("XLL", "average"), ("ALL", 173), ("PLL", 184), ("ALL", "x")])
    def test_bad_source(self, bad):
        with pytest.raises(InputError):
            K.ligament_constants(*bad)

    def test_tested_ranges(self):
        # MODEL.md §5c: ligaments 0 ... 0.05 in at 0.5-1 in/s
        for g in ("ALL", "PLL"):
            r = K.tested_range(g)
            assert (r.x_lo, r.x_hi, r.v_max, r.stated) == (0.0, 0.05, 1.0, True)
        arch = K.tested_range("arch")
        assert (arch.x_lo, arch.x_hi, arch.stated) == (0.0, 0.05, False)
        disc = K.tested_range("disc")
        assert disc.x_lo == pytest.approx(0.000733, abs=5e-7)
        assert disc.x_hi == pytest.approx(0.2569, abs=5e-5)
        assert not disc.stated
        r_si = K.tested_range("PLL", "N-m-s")
        assert r_si.x_hi == pytest.approx(0.05 * 0.0254, rel=1e-15)
        assert r_si.v_max == pytest.approx(0.0254, rel=1e-15)
        assert list(K.tested_range("PLL").contains([-0.01, 0.0, 0.03, 0.06])) == [False, True, True, False]
        assert list(K.tested_range("PLL").contains([0.03, 0.03], [0.9, -1.5])) == [True, False]


# --------------------------------------------------------------------------- branch and slack

class TestBranch:
    @pytest.mark.parametrize("group", list(BRANCH_TABLE))
    def test_branch_matches_model_table(self, group):
        c, lo, hi, p_lo, p_hi, dec = BRANCH_TABLE[group]
        br = rising_branch(c)
        assert br.lo == pytest.approx(lo, abs=_half_ulp_tol(dec[0]))
        assert br.hi == pytest.approx(hi, abs=_half_ulp_tol(dec[1]))
        assert _poly(c, br.lo) == pytest.approx(p_lo, abs=_half_ulp_tol(dec[2]))
        assert _poly(c, br.hi) == pytest.approx(p_hi, abs=_half_ulp_tol(dec[3]))

    @pytest.mark.parametrize("group", list(BRANCH_TABLE))
    def test_branch_ends_are_roots_of_derivative(self, group):
        c = BRANCH_TABLE[group][0]
        br = rising_branch(c)
        scale = abs(c[1]) + abs(2 * c[2] * br.hi) + abs(3 * c[3] * br.hi**2)
        assert abs(_dpoly(c, br.lo)) < 1e-12 * scale
        assert abs(_dpoly(c, br.hi)) < 1e-12 * scale
        inside = np.linspace(br.lo, br.hi, 1001)[1:-1]
        assert np.all(_dpoly(c, inside) > 0)
        w = br.hi - br.lo
        assert _dpoly(c, br.lo - 0.01 * w) < 0 and _dpoly(c, br.hi + 0.01 * w) < 0

    def test_other_polynomial_shapes(self):
        assert rising_branch((0, 1, 0, 0, 0)) == RisingBranch(-math.inf, math.inf)
        br = rising_branch((0, -2, 1, 0, 0))  # P' = -2 + 2x: rising for x >= 1
        assert (br.lo, br.hi) == (1.0, math.inf)
        br = rising_branch((0, 2, -1, 0, 0))  # P' = 2 - 2x
        assert (br.lo, br.hi) == (-math.inf, 1.0)
        br = rising_branch((0, 1, 0, 1, 0))  # monotone cubic
        assert (br.lo, br.hi) == (-math.inf, math.inf)
        br = rising_branch((0, 3, -6, 1, 0))  # P' = 3 - 12x + 3x^2: roots 2 -+ sqrt(3); upper piece
        assert br.lo == pytest.approx(2 + math.sqrt(3), rel=1e-14) and br.hi == math.inf

    def test_branch_contains(self):
        br = rising_branch(PLL)
        assert list(br.contains([br.lo, 0.0, br.hi, 0.2, -0.1])) == [True, True, True, False, False]


class TestSlackRule:
    @pytest.mark.parametrize("group", list(SLACK_ROOTS))
    def test_ligament_roots(self, group):
        c = BRANCH_TABLE[group][0]
        rule = slack_rule(c)
        assert rule.mode == "root"
        assert rule.x_off == pytest.approx(SLACK_ROOTS[group], abs=_half_ulp_tol(6))
        assert abs(_poly(c, rule.x_off)) < 1e-13 * (abs(c[0]) + abs(c[1] * rule.x_off))
        assert slack_threshold(c) == rule.x_off

    def test_disc_ramp(self):
        rule = slack_rule(DISC)
        assert rule.mode == "ramp" and rule.x_off == 0.0
        assert rule.x_lo == pytest.approx(0.000733, abs=5e-7)
        assert rule.p_lo == pytest.approx(1.3986, abs=5e-5)

    def test_smooth_laws_misbehave_below_branch(self):
        # MODEL.md §5: P.L.L. P(-0.05 in) = +39.5 lb without slack. MODEL.md also prints the disc's
        # P(-0.01 in) as +8.1 lb; by hand 1.4288 + 0.825037 + 5.64136201 + 0.1459721075 = 8.0412
        # (MODEL.md's 8.1 is a rounding slip).
        assert float(TissueLaw(PLL, form="off").force(-0.05)) == pytest.approx(39.5, abs=0.05)
        assert float(TissueLaw(DISC, kind="compression", form="off").force(-0.01)) == pytest.approx(
            1.4288 + 0.825037 + 5.64136201 + 0.1459721075, rel=1e-13)
        assert float(TissueLaw(PLL, form="off", slack=True).force(-0.05)) == 0.0
        assert float(TissueLaw(DISC, kind="compression", form="off", slack=True).force(-0.01)) == 0.0

    @pytest.mark.parametrize("group", list(BRANCH_TABLE))
    @pytest.mark.parametrize("form", ["dissipative", "off"])
    def test_slack_continuity_in_x(self, group, form):
        c = BRANCH_TABLE[group][0]
        law = TissueLaw(c, kind=KIND[group], form=form, slack=True)
        rule = law.slack_rule
        kinks = [rule.x_off] + ([rule.x_lo] if rule.mode == "ramp" else [])
        for v in (0.0, 0.7, -0.7):
            for xk in kinks:
                eps = 1e-10 * max(abs(xk), 1e-3)
                below, above = law.force(xk - eps, v), law.force(xk + eps, v)
                # the jump is at most the slope times 2 eps: continuous
                assert abs(float(above - below)) < 1e-5, (xk, v)
        # continuity of the whole curve on a fine grid (v = 0): max step bounded by slope x dx
        x = np.linspace(-0.05, 0.1, 150001)
        p = law.force(x, 0.0)
        slope_max = np.max(np.abs(law.evaluate(x, 0.0)[1]))
        assert np.max(np.abs(np.diff(p))) <= slope_max * (x[1] - x[0]) * 1.01

    def test_disc_ramp_values(self):
        law = TissueLaw(DISC, kind="compression", form="off", slack=True)
        x_lo = law.branch.lo
        p_lo = _poly(DISC, x_lo)
        assert float(law.force(0.5 * x_lo)) == pytest.approx(0.5 * p_lo, rel=1e-14)
        assert float(law.force(0.0)) == 0.0
        assert float(law.evaluate(0.5 * x_lo)[1]) == pytest.approx(p_lo / x_lo, rel=1e-14)
        # above x_lo: the polynomial itself
        assert float(law.force(0.01)) == pytest.approx(_poly(DISC, 0.01), rel=1e-14)

    def test_x_xdot_jump_at_root(self):
        # MODEL.md §5: with the paper's form the force jumps by A5 |x_s| |v| at x_s
        law = TissueLaw(ALL, form="x_xdot", slack=True)
        xs = law.slack_threshold
        v = -0.8
        jump = float(law.force(xs * (1 - 1e-12), v) - law.force(xs * (1 + 1e-12), v))
        assert jump == pytest.approx(ALL[4] * abs(xs) * abs(v), rel=1e-6)
        # MODEL.md: active for x >= x_s, so the root itself carries the velocity force
        assert float(law.force(xs, v)) == pytest.approx(ALL[4] * abs(xs) * abs(v), rel=1e-6)

    @pytest.mark.parametrize("form", VELOCITY_FORMS)
    def test_slack_never_wrong_sign(self, form):
        for group, row in BRANCH_TABLE.items():
            law = TissueLaw(row[0], kind=KIND[group], form=form, slack=True)
            x, v = np.meshgrid(np.linspace(-0.1, 0.6, 701), np.linspace(-3, 3, 13))
            p, dpx, dpv = law.evaluate(x, v)
            assert np.all(p >= 0.0)
            assert np.all(dpx[p == 0.0] == 0.0) and np.all(dpv[p == 0.0] == 0.0)
            assert np.all(p[x < law.slack_threshold] == 0.0)
            if law.slack_rule.mode == "ramp":
                assert np.all(p[x <= 0.0] == 0.0)

    def test_slack_rule_cannot_serve(self):
        # P(x_lo) > 0 with x_lo <= 0: no ramp can be built
        c = (10.0, 1.0, 0.0, -1.0, 0.0)
        with pytest.raises(InputError, match="x_lo"):
            slack_rule(c)
        with pytest.raises(InputError):
            TissueLaw(c, slack=True)
        law = TissueLaw(c)  # without slack it is a valid smooth law
        assert law.slack_rule is None and math.isnan(law.slack_threshold)
        # a law that never reaches zero on its branch
        with pytest.raises(InputError, match="zero force"):
            slack_rule((-100.0, 1.0, 0.0, -1.0, 0.0))

    def test_root_rule_with_unbounded_branch(self):
        rule = slack_rule((-2.0, 4.0, 0.0, 0.0, 0.0))  # linear: root at 0.5
        assert rule.mode == "root" and rule.x_off == pytest.approx(0.5, rel=1e-15)


# --------------------------------------------------------------------------- evaluation

def _grid_law(group, form, slack, units_="lb-in-s"):
    law = TissueLaw(BRANCH_TABLE[group][0], kind=KIND[group], form=form, slack=slack)
    return law.to_units(units_) if units_ != "lb-in-s" else law


class TestEvaluate:
    @pytest.mark.parametrize("group", list(BRANCH_TABLE))
    def test_velocity_forms(self, group):
        c = BRANCH_TABLE[group][0]
        a5 = c[4]
        for x in (-0.005, 0.0, 0.02):
            for v in (-1.0, 0.5):
                el = _poly(c, x)
                want = {"dissipative": el + a5 * max(x, 0.0) * v, "x_xdot": el + a5 * x * v,
                        "xdot": el + a5 * v, "off": el}
                for form, w in want.items():
                    got = float(TissueLaw(c, form=form).force(x, v))
                    assert got == pytest.approx(w, rel=1e-13, abs=1e-12), (form, x, v)

    @pytest.mark.parametrize("form", VELOCITY_FORMS)
    @pytest.mark.parametrize("slack", [False, True])
    @pytest.mark.parametrize("group", list(BRANCH_TABLE))
    def test_derivatives_central_differences(self, group, form, slack):
        law = _grid_law(group, form, slack)
        rng = np.random.default_rng(7)
        x = rng.uniform(-0.03, 0.3, 4000)
        v = rng.uniform(-2.0, 2.0, 4000)
        p, dpx, dpv = law.evaluate(x, v)
        c = law.constants
        hx, hv = 1e-7, 1e-5
        fx_plus, fx_minus = law.force(x + hx, v), law.force(x - hx, v)
        fv_plus, fv_minus = law.force(x, v + hv), law.force(x, v - hv)
        # skip stencils that straddle a kink: the one-sided differences must agree up to
        # the smooth curvature term P'' h (and rounding)
        curv = 2 * abs(c[2]) + 6 * abs(c[3]) * (np.abs(x) + hx) + 2 * abs(c[4]) * np.abs(v)
        tol_x = 1e-4 * (1 + np.abs(dpx)) + 2 * curv * hx
        tol_v = 1e-4 * (1 + np.abs(dpv))
        fwd, bwd = (fx_plus - p) / hx, (p - fx_minus) / hx
        smooth_x = np.abs(fwd - bwd) <= tol_x
        fwd_v, bwd_v = (fv_plus - p) / hv, (p - fv_minus) / hv
        smooth_v = np.abs(fwd_v - bwd_v) <= tol_v
        assert smooth_x.mean() > 0.9 and smooth_v.mean() > 0.9
        cdx = (fx_plus - fx_minus) / (2 * hx)
        cdv = (fv_plus - fv_minus) / (2 * hv)
        np.testing.assert_array_less(np.abs(cdx - dpx)[smooth_x], tol_x[smooth_x])
        np.testing.assert_array_less(np.abs(cdv - dpv)[smooth_v], tol_v[smooth_v])

    @pytest.mark.parametrize("form", ["x_xdot", "xdot", "off"])
    @pytest.mark.parametrize("group", list(BRANCH_TABLE))
    def test_derivatives_complex_step(self, group, form):
        # complex step on an independent transcription of Eq 2.1 (smooth forms, no slack)
        c = BRANCH_TABLE[group][0]
        coef = {"x_xdot": lambda x: c[4] * x, "xdot": lambda x: c[4] + 0 * x, "off": lambda x: 0 * x}[form]

        def f(x, v):
            return _poly(c, x) + coef(x) * v

        x = np.linspace(-0.02, 0.3, 333)
        v = np.linspace(-1.5, 1.5, 333)
        h = 1e-30
        want_dx = np.imag(f(x + 1j * h, v)) / h
        want_dv = np.imag(f(x, v + 1j * h)) / h
        _, dpx, dpv = TissueLaw(c, form=form).evaluate(x, v)
        np.testing.assert_allclose(dpx, want_dx, rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(dpv, want_dv, rtol=1e-12, atol=1e-12)

    def test_shapes_and_broadcasting(self):
        law = TissueLaw(PLL)
        p, dpx, dpv = law.evaluate(0.01, 0.0)
        assert p.shape == dpx.shape == dpv.shape == ()
        p, dpx, dpv = law.evaluate(np.zeros((4, 1)), np.zeros((1, 3)))
        assert p.shape == dpx.shape == dpv.shape == (4, 3)
        p, *_ = TissueLaw(PLL, slack=True).evaluate(np.zeros((4, 1)), np.zeros((1, 3)))
        assert p.shape == (4, 3)
        p, *_ = TissueLaw(DISC, slack=True).evaluate(0.1)
        assert p.shape == ()

    def test_function_wrapper_and_call(self):
        law = TissueLaw(ALL, form="x_xdot", slack=True)
        x = np.linspace(-0.02, 0.1, 7)
        for a, b in zip(evaluate(ALL, x, 0.3, form="x_xdot", slack=True), law.evaluate(x, 0.3),
                        strict=True):
            np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(law(x, 0.3), law.force(x, 0.3))

    def test_law_set_matches_single_laws(self):
        groups = list(BRANCH_TABLE)
        for form in VELOCITY_FORMS:
            for slack in (False, True):
                laws = [TissueLaw(BRANCH_TABLE[g][0], kind=KIND[g], form=form, slack=slack, name=g)
                        for g in groups]
                s = TissueLawSet.from_laws(laws)
                x = np.linspace(-0.03, 0.3, 301)[:, None] * np.ones(len(groups))
                v = np.linspace(-2, 2, 301)[:, None] * np.ones(len(groups))
                got = s.evaluate(x, v)
                for j, law in enumerate(laws):
                    want = law.evaluate(x[:, j], v[:, j])
                    for g, w in zip(got, want, strict=True):
                        np.testing.assert_array_equal(g[:, j], w)
                assert list(s.kappa) == [-1, 1, 1, 1]
                np.testing.assert_array_equal(s.in_branch(x)[:, 1], laws[1].in_branch(x[:, 1]))
        with pytest.raises(InputError):
            s.evaluate(np.zeros(3))
        with pytest.raises(InputError):
            TissueLawSet.from_laws([TissueLaw(PLL, form="off"), TissueLaw(PLL, form="x_xdot")])

    @pytest.mark.parametrize("form", VELOCITY_FORMS)
    def test_si_law_gives_si_force(self, form):
        # a law converted to SI evaluated at the SI deflection and rate gives the force in N
        law = TissueLaw(PLL, form=form)
        si = law.to_units("N-m-s")
        x = np.linspace(-0.015, 0.09, 50)
        v = np.linspace(-1.0, 1.0, 50)
        p_si, dpx_si, dpv_si = si.evaluate(x * 0.0254, v * 0.0254)
        p, dpx, dpv = law.evaluate(x, v)
        np.testing.assert_allclose(p_si, p * 4.4482216152605, rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(dpx_si, dpx * 4.4482216152605 / 0.0254, rtol=1e-12, atol=1e-6)
        np.testing.assert_allclose(dpv_si, dpv * 4.4482216152605 / 0.0254, rtol=1e-12, atol=1e-6)
        assert si.branch.lo == pytest.approx(law.branch.lo * 0.0254, rel=1e-12)
        assert si.to_units("lb-in-s").constants == pytest.approx(PLL, rel=1e-14)


class TestInvertStatic:
    @pytest.mark.parametrize("group", list(BRANCH_TABLE))
    def test_round_trip_on_branch(self, group):
        c, *_ = BRANCH_TABLE[group]
        law = TissueLaw(c, kind=KIND[group])
        br = law.branch
        p_targets = np.linspace(_poly(c, br.lo), _poly(c, br.hi), 57)
        x = law.invert_static(p_targets)
        assert np.all((x >= br.lo) & (x <= br.hi))
        np.testing.assert_allclose(_poly(c, x), p_targets, rtol=1e-12, atol=1e-10)
        assert float(invert_static(c, 5.0)) == float(law.invert_static(5.0))

    def test_preload_5lb(self):
        # §5.1 preload: A1 > 5 lb for P.L.L. and F7, so their deflection is negative (E14)
        assert float(TissueLaw(PLL).invert_static(5.0)) < 0.0
        assert float(TissueLaw(ARCH).invert_static(5.0)) < 0.0
        assert float(TissueLaw(ALL).invert_static(5.0)) > 0.0

    def test_with_slack(self):
        law = TissueLaw(PLL, slack=True)
        assert float(law.invert_static(0.0)) == law.slack_threshold
        disc = TissueLaw(DISC, kind="compression", slack=True)
        x_lo, p_lo = disc.branch.lo, _poly(DISC, disc.branch.lo)
        assert float(disc.invert_static(0.5)) == pytest.approx(0.5 * x_lo / p_lo, rel=1e-14)
        assert float(disc.invert_static(0.0)) == 0.0
        x = disc.invert_static(np.array([0.3, 1.0, 2.0, 100.0]))
        np.testing.assert_allclose(disc.force(x, 0.0), [0.3, 1.0, 2.0, 100.0], rtol=1e-12)

    @pytest.mark.parametrize("force", [-5.0, 200.0, math.nan])
    def test_out_of_branch_raises(self, force):
        with pytest.raises(InputError, match=r"P\.L\.L\..*static force.*\[-4\.08.*, 174\.9"):
            TissueLaw(PLL, name="P.L.L.").invert_static(force)

    def test_disc_cannot_carry_below_branch_without_slack(self):
        # MODEL.md §5c: a disc component force below 1.3986 lb is not on the rising branch
        with pytest.raises(InputError, match=r"1\.3985"):
            TissueLaw(DISC, kind="compression").invert_static(1.0)


# --------------------------------------------------------------------------- errors

BAD_CONSTANTS = [
    [1.0, 2.0, 3.0, 4.0],
    [1.0, 2.0, 3.0, 4.0, 5.0, 6.0],
    [1.0, 2.0, math.nan, 4.0, 5.0],
    [1.0, 2.0, 3.0, math.inf, 5.0],
    ["a", 2.0, 3.0, 4.0, 5.0],
    [True, 2.0, 3.0, 4.0, 5.0],
    [[1.0, 2.0, 3.0, 4.0, 5.0]],
    None,
    "12345",
    5.0,
    [1.0, 2.0, 3.0, 4.0, 1j],
]


class TestErrors:
    @pytest.mark.parametrize("bad", BAD_CONSTANTS)
    def test_bad_constants(self, bad):
        with pytest.raises(InputError, match=r"field 'elements\[2\]\.constants'.*5 finite real numbers"):
            check_constants(bad, "elements[2].constants")
        with pytest.raises(ValueError):
            TissueLaw(bad)

    @pytest.mark.parametrize("bad", [(1.0, -1.0, 0.0, -1.0, 0.0),  # A4 < 0, A3² < 3 A2 A4
                                     (1.0, 0.0, 0.0, -1.0, 0.0),  # A3² = 3 A2 A4: P' <= 0
                                     (1.0, -1.0, 0.0, 0.0, 0.0),  # falling line
                                     (1.0, 0.0, 0.0, 0.0, 5.0)])  # constant
    def test_no_rising_branch(self, bad):
        with pytest.raises(InputError, match=r"field 'disc'.*rising branch"):
            rising_branch(bad, "disc")
        with pytest.raises(InputError, match="rising branch"):
            TissueLaw(bad)

    def test_error_is_value_error_with_fields(self):
        with pytest.raises(ValueError) as info:
            TissueLaw((1, 2, 3), name="elements[0].constants")
        err = info.value
        assert isinstance(err, InputError)
        assert err.field == "elements[0].constants" and err.got == (1, 2, 3)

    @pytest.mark.parametrize("kwargs, field", [({"form": "viscous"}, "form"), ({"kind": "shear"}, "kind"),
                                               ({"units": "SI"}, "units"), ({"slack": "yes"}, "slack")])
    def test_bad_options(self, kwargs, field):
        with pytest.raises(InputError, match=f"field '{field}'"):
            TissueLaw(PLL, **kwargs)

    def test_immutable(self):
        law = TissueLaw(PLL)
        with pytest.raises(dataclasses.FrozenInstanceError):
            law.constants = ALL  # type: ignore[misc]
        assert law.replace(form="off").form == "off" and law.form == "dissipative"
        assert TissueLaw(list(PLL)) == law and hash(TissueLaw(np.array(PLL))) == hash(law)
