"""The engine side's ligament law through failure against the reference's own copy (MODEL.md §18)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mjjoint.errors import InputError
from mjjoint.law.failure import FIELDS, FailureLaw, load_failure_law
from mjjoint_reference.law import ligament_law as ref

GOOD = {"toe_end_m": 0.0012, "stiffness_N_per_m": 8.0e4, "yield_m": 0.0031, "yield_force_N": 8.0e4 * 0.0025,
        "failure_m": 0.0045, "failure_force_N": 260.0, "decay_m": 0.0015}


def _fields(x_t, k, dy, df, extra, lam, c=0.0):
    x_y = x_t + dy
    f_y = k * (x_y - x_t / 2) + c * k * x_t / 2
    return {"toe_end_m": x_t, "stiffness_N_per_m": k, "yield_m": x_y, "yield_force_N": f_y,
            "failure_m": x_y + df, "failure_force_N": f_y + k * df / 3 + extra, "decay_m": lam,
            "toe_stiffness_N_per_m": c * k}


@settings(max_examples=60, deadline=None)
@given(x_t=st.floats(0.0, 0.005), k=st.floats(1e3, 1e6), dy=st.floats(1e-4, 0.005), df=st.floats(1e-4, 0.005),
       extra=st.floats(0.0, 500.0), lam=st.floats(1e-4, 0.01), c=st.one_of(st.just(0.0), st.floats(0.0, 1.0)),
       seed=st.integers(0, 2 ** 31))
@pytest.mark.slow
def test_engine_law_equals_reference_along_a_history(x_t, k, dy, df, extra, lam, c, seed):
    fields = _fields(x_t, k, dy, df, extra, lam, c)
    law, other = FailureLaw.from_fields(fields), ref.parse_ligament_law(fields)
    rng = np.random.default_rng(seed)
    path = np.cumsum(rng.normal(0.0, 0.0008, 300))
    expected, reached = ref.carry_history(other, path)
    state = 0.0
    got = np.empty(path.size)
    for i, x in enumerate(path):  # one step at a time, as an engine carries its state
        got[i] = float(law.force(x, state))
        state = float(law.advance(state, x))
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-9 * max(1.0, fields["failure_force_N"]))
    p, dp, _ = law.evaluate(path, np.concatenate([[0.0], reached[:-1]]))
    rp, rdp = ref.force(other, path, np.concatenate([[0.0], reached[:-1]]))
    np.testing.assert_allclose(p, rp, rtol=1e-12, atol=1e-9 * max(1.0, fields["failure_force_N"]))
    np.testing.assert_allclose(dp, rdp, rtol=1e-9, atol=1e-6 * k)


def test_failed_ligament_stays_failed():
    law = FailureLaw.from_fields(GOOD)
    state = 0.0
    for x in np.linspace(0.0, 0.012, 121):
        state = float(law.advance(state, x))
    assert law.failed(state)
    back = np.linspace(0.012, 0.002, 50)
    reload = np.linspace(0.002, 0.0045, 30)
    forces = law.force(np.concatenate([back, reload]), state)
    ceiling = float(law.damage(state)[0]) * GOOD["failure_force_N"]
    assert ceiling < 1e-6 * GOOD["failure_force_N"]
    assert np.all(forces <= ceiling)
    assert float(law.force(0.0045, 0.0)) == pytest.approx(260.0)  # the intact law there


def test_c1_at_every_join():
    law = FailureLaw.from_fields(GOOD)
    for x0 in (0.0, GOOD["toe_end_m"], GOOD["yield_m"], GOOD["failure_m"]):
        x = np.array([x0 - 1e-10, x0 + 1e-10])
        p, dp, _ = law.evaluate(x, x)
        assert abs(p[1] - p[0]) < 1e-4 and abs(dp[1] - dp[0]) < 1e-3 * GOOD["stiffness_N_per_m"]


SLOPED = _fields(0.0012, 8.0e4, 0.0019, 0.0014, 20.0, 0.0015, c=0.3)
"""GOOD's shape with a toe that starts at 0.3 k."""


def test_a_toe_with_an_initial_slope_starts_at_it_and_joins_c1():
    law = FailureLaw.from_fields(SLOPED)
    k, k0, x_t = SLOPED["stiffness_N_per_m"], SLOPED["toe_stiffness_N_per_m"], SLOPED["toe_end_m"]
    p, dp = law.intact(np.array([1e-9, x_t, SLOPED["yield_m"]]))
    assert dp[0] == pytest.approx(k0, rel=1e-5) and p[0] == pytest.approx(k0 * 1e-9, rel=1e-5)
    assert p[1] == pytest.approx((k + k0) * x_t / 2, rel=1e-14) and dp[1] == pytest.approx(k, rel=1e-14)
    assert p[2] == pytest.approx(SLOPED["yield_force_N"], rel=1e-14)
    for x0 in (x_t, SLOPED["yield_m"], SLOPED["failure_m"]):
        x = np.array([x0 - 1e-10, x0 + 1e-10])
        p, dp, _ = law.evaluate(x, x)
        assert abs(p[1] - p[0]) < 1e-4 and abs(dp[1] - dp[0]) < 1e-3 * k


def test_a_zero_toe_slope_is_the_zero_slope_toe_bit_for_bit():
    """The law without the field computes what it computed before the toe slope existed (the shipped P.L.L.s)."""
    law = FailureLaw.from_fields(GOOD)
    other = ref.parse_ligament_law(GOOD)
    k, x_t = GOOD["stiffness_N_per_m"], GOOD["toe_end_m"]
    x = np.linspace(1e-6, x_t, 97)
    assert np.array_equal(law.intact(x)[0], 0.5 * x * (k * x / x_t))
    assert np.array_equal(ref.envelope(other, x)[0], k * x ** 2 / (2.0 * x_t))
    lin = np.linspace(x_t * 1.01, GOOD["yield_m"], 33)
    assert np.array_equal(law.intact(lin)[0], k * (lin - 0.5 * x_t))
    assert np.array_equal(ref.envelope(other, lin)[0], k * (lin - 0.5 * x_t))


@pytest.mark.parametrize(("field", "value"), [("stiffness_N_per_m", -5.0), ("failure_m", 0.003),
                                              ("yield_force_N", 150.0), ("failure_force_N", 200.0),
                                              ("decay_m", -1e-3), ("yield_m", "x"), ("toe_stiffness_N_per_m", -1.0),
                                              ("toe_stiffness_N_per_m", 9.0e4), ("toe_stiffness_N_per_m", "x")])
def test_bad_file_names_file_and_field(tmp_path, field, value):
    path = tmp_path / "laws.json"
    path.write_text(json.dumps({"ALL": dict(GOOD, **{field: value})}), encoding="utf-8")
    with pytest.raises(InputError) as info:
        load_failure_law(path, "ALL")
    assert info.value.field == f"ALL.{field}" and str(path) in str(info.value)


def test_round_trip_of_fields():
    law = FailureLaw.from_fields(GOOD)
    assert tuple(law.as_dict())[:7] == FIELDS and FailureLaw.from_fields(law.as_dict()) == law


def test_rate_factor_equals_reference():
    fields = dict(GOOD, rate_sensitivity=0.12, reference_strain_rate_per_s=0.5)
    law, other = FailureLaw.from_fields(fields), ref.parse_ligament_law(fields)
    x = np.linspace(0.0, 0.01, 41)
    rates = np.geomspace(0.01, 300.0, 41)
    p, _, dp_drate = law.evaluate(x, x, rates)
    np.testing.assert_allclose(p, ref.force(other, x, x, rates)[0], rtol=1e-13, atol=1e-12)
    h = 1e-6 * rates
    fd = (law.force(x, x, rates + h) - law.force(x, x, rates - h)) / (2 * h)
    fast = rates > 0.5 * (1 + 1e-5)
    np.testing.assert_allclose(dp_drate[fast], fd[fast], rtol=1e-6, atol=1e-9)
    with pytest.raises(InputError, match="rate_sensitivity"):
        law.with_rate(-0.1)
