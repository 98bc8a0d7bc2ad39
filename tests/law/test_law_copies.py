"""The two copies of the Eq 2.1 law agree: mjjoint.law.tissue and the reference solver's own.

DESIGN.md §2a keeps the tissue law twice on purpose (``mjjoint/law/tissue.py`` for the
engine, ``mjjoint_reference/law/law.py`` for the independent solver), so that a bug in one
cannot hide in the cross-check. This test compares them on dense grids of x and v
for every element's constants (the shipped joints, the §5.1 average set, the four
per-test sets of Table 4.1, the E13 alternative disc, and the default set in SI),
every velocity form, slack on and off, to 1e-12 relative.

"Relative" is taken to the size of the terms being summed (|A1| + |A2 x| + ...):
near a zero of P the relative difference to |P| itself measures only cancellation.
Points exactly on a kink of the slack rule, where the two copies may pick different
one-sided values, are left to :func:`test_exactly_at_the_slack_root`.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from mjjoint.law import constants as K
from mjjoint.law.tissue import VELOCITY_FORMS, TissueLaw, TissueLawSet
from mjjoint_reference.law.law import LawSet, rising_branch, slack_zone
from tests.helpers import DATA

RTOL = 1e-12


def _law_sets():
    """Named (constants (m, 5), length scale, units) sets covering every element."""
    sets = {}
    for name in ("c7t1_paper.json", "c7t1_paper_m35.json"):
        joint = json.loads((DATA / name).read_text())
        sets[name] = (np.array([e["constants"] for e in joint["elements"]], dtype=float), 1.0, "lb-in-s")
    pcs = [K.paper_constants(), *K.per_test_constant_sets(), K.paper_constants(scale_disc_a5=True)]
    for pc in pcs:
        sets[pc.source + (" disc A5 scaled" if pc.disc[4] != pc.PLL[4] else "")] = (
            np.array([pc.disc, pc.ALL, pc.PLL, pc.arch], dtype=float), 1.0, "lb-in-s")
    for form in ("x_xdot", "xdot"):
        si = K.paper_constants(units="N-m-s", form=form)
        sets[f"SI ({form} dimensions)"] = (np.array([si.disc, si.ALL, si.PLL, si.arch]), 0.0254, "N-m-s")
    return sets


LAW_SETS = _law_sets()
V_IN = np.array([-2.0, -1.0, -0.5, -0.01, -1e-6, 0.0, 1e-6, 0.01, 0.5, 1.0, 2.0])  # in/s


def _grid(law: TissueLaw, scale: float) -> np.ndarray:
    """Deflections for one channel: a dense sweep plus points just either side of every kink."""
    base = np.linspace(-0.06, 0.6, 3301) * scale
    kinks = [0.0, law.branch.lo, law.branch.hi]
    if law.slack_rule is not None:
        kinks += [law.slack_rule.x_off, law.slack_rule.x_lo]
    near = []
    for k in kinks:
        s = max(abs(k), 1e-3 * scale)
        near += [k + d * s for d in (-1e-6, -1e-9, 1e-9, 1e-6)]
    # exact points that are no kink of either copy (the disc's x_lo is a kink of its ramp)
    exact = [0.0, law.branch.hi, law.branch.lo if law.slack_rule.mode == "root" else law.branch.hi]
    return np.sort(np.concatenate([base, near, exact]))


def _mesh(constants, scale, form, slack, units_):
    m = constants.shape[0]
    laws = [TissueLaw(tuple(constants[i]), form=form, slack=slack, units=units_) for i in range(m)]
    xs = np.stack([_grid(law, scale) for law in laws], axis=1)  # (nx, m)
    vs = V_IN * scale
    x = np.repeat(xs, len(vs), axis=0)
    v = np.tile(vs, xs.shape[0])[:, None] * np.ones(m)
    return x, v


@pytest.mark.parametrize("slack", [False, True], ids=["smooth", "slack"])
@pytest.mark.parametrize("form", VELOCITY_FORMS)
@pytest.mark.parametrize("set_name", list(LAW_SETS))
def test_copies_agree_on_dense_grids(set_name, form, slack):
    constants, scale, units_ = LAW_SETS[set_name]
    x, v = _mesh(constants, scale, form, slack, units_)
    names = [f"channel {i}" for i in range(constants.shape[0])]
    ref = LawSet(constants, form, slack, names)
    mine = TissueLawSet(constants, form, slack, names=names, units=units_)
    p_r, dx_r, dv_r = ref.evaluate(x, v)
    p_m, dx_m, dv_m = mine.evaluate(x, v)
    a = constants
    ax = np.abs(x)
    vel_x = np.ones_like(ax) if form == "xdot" else ax
    vel_on = 0.0 if form == "off" else 1.0
    s_p = (np.abs(a[:, 0]) + np.abs(a[:, 1]) * ax + np.abs(a[:, 2]) * ax**2 + np.abs(a[:, 3]) * ax**3
           + vel_on * np.abs(a[:, 4]) * vel_x * np.abs(v))
    s_dx = (np.abs(a[:, 1]) + 2 * np.abs(a[:, 2]) * ax + 3 * np.abs(a[:, 3]) * ax**2
            + vel_on * np.abs(a[:, 4]) * np.abs(v) + np.abs(dx_r))
    s_dv = vel_on * np.abs(a[:, 4]) * vel_x + np.abs(dv_r) + 1e-300
    assert np.all(np.abs(p_m - p_r) <= RTOL * s_p), np.max(np.abs(p_m - p_r) / s_p)
    # derivatives: exclude points on the clipping boundary (total force within rounding of 0)
    if slack:
        unclipped = TissueLawSet(constants, form, False, units=units_).evaluate(x, v)[0]
        on_edge = np.abs(unclipped) <= 1e-10 * s_p
        assert on_edge.mean() < 1e-3
    else:
        on_edge = np.zeros(x.shape, dtype=bool)
    ok = ~on_edge
    err_dx = np.abs(dx_m - dx_r) / s_dx
    err_dv = np.abs(dv_m - dv_r) / s_dv
    assert np.all(err_dx[ok] <= RTOL), np.max(err_dx[ok])
    assert np.all(err_dv[ok] <= RTOL), np.max(err_dv[ok])
    if slack:  # the grids do exercise the slack rule
        assert np.any(p_r == 0.0) and np.any(p_r > 0.0)


@pytest.mark.parametrize("set_name", list(LAW_SETS))
def test_branches_and_slack_thresholds_agree(set_name):
    constants, _, units_ = LAW_SETS[set_name]
    for c in constants:
        law = TissueLaw(tuple(c), units=units_)
        br = rising_branch(c)
        assert law.branch.lo == pytest.approx(br.lo, rel=RTOL, abs=0)
        assert law.branch.hi == pytest.approx(br.hi, rel=RTOL, abs=0)
        zone = slack_zone(c, br)
        rule = law.slack_rule
        assert rule is not None
        assert zone.kind == rule.mode
        assert rule.x_off == pytest.approx(zone.x_s, rel=RTOL, abs=0)
        assert rule.p_lo == pytest.approx(zone.p_lo, rel=RTOL, abs=0)


@pytest.mark.parametrize("slack", [False, True])
def test_static_inverse_agree(slack):
    pc = K.paper_constants()
    c = np.array([pc.disc, pc.ALL, pc.PLL, pc.arch])
    ref = LawSet(c, "dissipative", slack)
    for i in range(4):
        law = TissueLaw(tuple(c[i]), slack=slack)
        for p in (1.4, 2.0, 5.0, 20.0, 100.0):
            assert float(law.invert_static(p)) == pytest.approx(ref.invert_static(p, i), rel=1e-12)


def _at_root_cases():
    pc = K.paper_constants()
    for name, c in (("A.L.L.", pc.ALL), ("P.L.L.", pc.PLL), ("arch", pc.arch)):
        yield pytest.param(np.array(c), id=name)


@pytest.mark.parametrize("c", list(_at_root_cases()))
def test_exactly_at_the_slack_root(c):
    """At x = x_s exactly, MODEL.md §5 makes the ligament active ("active for x ≥ x_s").

    With the paper's form and v < 0 the element there carries ``A5·|x_s|·|v|``
    (the jump MODEL.md §5 describes). The reference's copy is checked at the same point by
    the next test.
    """
    zone = slack_zone(c, rising_branch(c))
    x_s = zone.x_s
    v = -0.8
    law = TissueLaw(tuple(c), form="x_xdot", slack=True)
    assert law.slack_threshold == pytest.approx(x_s, rel=1e-13)  # the two roots agree to rounding
    for x in (law.slack_threshold,):
        want = c[0] + c[1] * x + c[2] * x**2 + c[3] * x**3 + c[4] * x * v
        assert float(law.force(x, v)) == pytest.approx(want, rel=1e-9)
        assert want == pytest.approx(c[4] * abs(x_s) * abs(v), rel=1e-9)


@pytest.mark.parametrize("c", list(_at_root_cases()))
def test_reference_exactly_at_the_slack_root(c):
    zone = slack_zone(c, rising_branch(c))
    ref = LawSet(c[None, :], "x_xdot", True)
    p, _, _ = ref.evaluate(np.array([zone.x_s]), np.array([-0.8]))
    assert float(p[0]) == pytest.approx(c[4] * abs(zone.x_s) * 0.8, rel=1e-9)
