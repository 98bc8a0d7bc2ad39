"""The reference's ligament law through failure (MODEL.md §18): regions, joins, damage kept, bad parameters."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mjjoint_reference import InputError
from mjjoint_reference.law.ligament_law import (
    carry_history,
    damage_factor,
    envelope,
    failed,
    force,
    load_ligament_law,
    parse_ligament_law,
)

GOOD = {"toe_end_m": 0.001, "stiffness_N_per_m": 1.0e5, "yield_m": 0.003, "yield_force_N": 250.0,
        "failure_m": 0.004, "failure_force_N": 300.0, "decay_m": 0.001}
LAW = parse_ligament_law(GOOD)


def test_regions_take_their_stated_values():
    e, de = envelope(LAW, [-0.001, 0.0, 0.0005, 0.001, 0.002, 0.003, 0.004, 0.01])
    # slack, toe k x^2/(2 x_t), linear k (x - x_t/2), yield, peak, plateau of the envelope
    np.testing.assert_allclose(e, [0.0, 0.0, 12.5, 50.0, 150.0, 250.0, 300.0, 300.0], rtol=1e-12)
    np.testing.assert_allclose(de[[2, 3, 4, 6]], [50000.0, 1.0e5, 1.0e5, 0.0], rtol=1e-12, atol=1e-9)


SLOPED = dict(GOOD, toe_stiffness_N_per_m=4.0e4, yield_force_N=270.0, failure_force_N=320.0)
"""GOOD with a toe that starts at 0.4 k: F_y = k (x_y - x_t/2) + k0 x_t/2 = 250 + 20 N (and its peak 20 N higher)."""


def test_a_toe_with_an_initial_slope_takes_its_stated_values():
    law = parse_ligament_law(SLOPED)
    e, de = envelope(law, [0.0, 1e-7, 0.0005, 0.001, 0.002, 0.003])
    # toe k0 x + (k - k0) x^2/(2 x_t), linear k (x - x_t/2) + k0 x_t/2
    np.testing.assert_allclose(e, [0.0, 4.0e4 * 1e-7 + 6.0e4 * 1e-14 / 0.002, 20.0 + 7.5, 70.0, 170.0, 270.0],
                               rtol=1e-12)
    np.testing.assert_allclose(de[1:5], [4.0e4 + 6.0e4 * 1e-4, 7.0e4, 1.0e5, 1.0e5], rtol=1e-12)
    x0, h = GOOD["toe_end_m"], 1e-9
    e, de = envelope(law, [x0 - h, x0 + h])
    assert abs(e[1] - e[0]) < 1e-3 and abs(de[1] - de[0]) < 1e-3 * law.stiffness


@pytest.mark.parametrize("at", ["toe_end_m", "yield_m", "failure_m"])
def test_regions_join_c1(at):
    x0 = GOOD[at]
    h = 1e-9
    e, de = envelope(LAW, [x0 - h, x0, x0 + h])
    assert abs(e[2] - e[0]) < 1e-3  # C0: a jump would be of order newtons
    assert abs(de[2] - de[0]) < 1e-3 * LAW.stiffness  # C1: same slope from both sides


def test_derivative_matches_finite_difference_on_loading():
    x = np.linspace(1e-4, 0.008, 157)
    _, dp = force(LAW, x, x)
    h = 1e-8
    fd = (force(LAW, x + h, x + h)[0] - force(LAW, x - h, x - h)[0]) / (2 * h)
    np.testing.assert_allclose(dp, fd, rtol=1e-5, atol=1e-3)


def test_traumatic_region_rises_to_the_peak():
    x = np.linspace(GOOD["yield_m"], GOOD["failure_m"], 1001)
    e, de = envelope(LAW, x)
    assert np.all(np.diff(e) >= 0.0) and e.max() == pytest.approx(300.0)
    assert np.all(de >= -1e-9)


def test_damage_kept_after_failure():
    # load past failure, come back to 2 mm, reload to the yield deflection: the failed ligament stays failed
    path = np.concatenate([np.linspace(0, 0.008, 81), np.linspace(0.008, 0.002, 61), np.linspace(0.002, 0.003, 11)])
    p, x_max = carry_history(LAW, path)
    residual = float(damage_factor(LAW, 0.008)[0][()]) * GOOD["failure_force_N"]
    assert residual < 1e-4  # 4 decay lengths past failure: exp(-16) of the peak
    after = slice(81, None)
    assert np.all(x_max[after] == pytest.approx(0.008))
    assert np.all(failed(LAW, x_max[after]))
    assert np.all(p[after] <= residual + 1e-12)
    intact, _ = envelope(LAW, path[after])
    assert intact.min() == pytest.approx(150.0)  # an undamaged ligament would carry 150 N or more there


def test_no_damage_below_failure():
    path = np.concatenate([np.linspace(0, 0.0038, 40), np.linspace(0.0038, 0.002, 20)])
    p, x_max = carry_history(LAW, path)
    np.testing.assert_array_equal(p, envelope(LAW, path)[0])
    assert not np.any(failed(LAW, x_max))


def test_history_in_pieces_equals_history_at_once():
    path = np.sin(np.linspace(0, 9, 200)) * 0.006 + 0.002
    whole, _ = carry_history(LAW, path)
    first, r1 = carry_history(LAW, path[:90])
    second, _ = carry_history(LAW, path[90:], x_max0=float(r1[-1]))
    np.testing.assert_array_equal(np.concatenate([first, second]), whole)


@pytest.mark.parametrize(("field", "value", "says"), [
    ("stiffness_N_per_m", -1.0e5, "stiffness > 0"),
    ("failure_m", 0.0025, "failure before yield"),
    ("yield_force_N", 260.0, "must join"),
    ("failure_force_N", 270.0, "without overshoot"),
    ("decay_m", 0.0, "decay length > 0"),
    ("toe_end_m", float("nan"), "finite number"),
    ("toe_stiffness_N_per_m", -1.0, "toe slope in [0, k"),
    ("toe_stiffness_N_per_m", 1.5e5, "toe slope in [0, k"),
    ("toe_stiffness_N_per_m", "stiff", "finite number"),
])
def test_bad_parameters_name_file_and_field(tmp_path, field, value, says):
    bad = dict(GOOD, **{field: value})
    path = tmp_path / "law.json"
    path.write_text(json.dumps(bad), encoding="utf-8")
    with pytest.raises(InputError) as info:
        load_ligament_law(str(path))
    assert info.value.field == field
    assert str(path) in str(info.value) and says in str(info.value)


def test_good_file_loads(tmp_path):
    path = tmp_path / "law.json"
    path.write_text(json.dumps(GOOD), encoding="utf-8")
    assert load_ligament_law(str(path)) == LAW


def test_rate_factor_scales_force_above_the_reference_rate():
    fast = parse_ligament_law(dict(GOOD, rate_sensitivity=0.1, reference_strain_rate_per_s=0.5))
    assert fast.rate_sensitivity == 0.1 and LAW.rate_sensitivity == 0.0  # default: quasi-static
    x = np.array([0.002, 0.0035, 0.004])
    slow, _ = force(fast, x, x, 0.2)
    np.testing.assert_array_equal(slow, force(LAW, x, x)[0])  # below the reference rate: quasi-static
    quick, _ = force(fast, x, x, 0.5 * np.e ** 2)
    np.testing.assert_allclose(quick, 1.2 * slow, rtol=1e-14)
    p, _ = carry_history(fast, x, strain_rates=[0.5, 20.0, 150.0])
    np.testing.assert_allclose(p / slow, 1.0 + 0.1 * np.log(np.array([0.5, 20.0, 150.0]) / 0.5), rtol=1e-14)


@pytest.mark.parametrize(("field", "value"), [("rate_sensitivity", -0.1), ("reference_strain_rate_per_s", 0.0)])
def test_bad_rate_fields(field, value):
    with pytest.raises(InputError) as info:
        parse_ligament_law(dict(GOOD, **{field: value}), "laws.json")
    assert info.value.field == field and "laws.json" in str(info.value)
