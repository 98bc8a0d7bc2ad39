"""The dynamic reference's guard against impractically long histories and its progress inside a long load interval
(mjjoint_reference/dynamic/dynamic.py: stiffest_frequency, check_duration, integrate_rows)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import mjjoint_reference.dynamic.dynamic as dynamic
from mjjoint_reference import InputError, Loads, load_joint, load_loads
from mjjoint_reference.dynamic.dynamic import PERIODS_LIMIT, solve_dynamic, stiffest_frequency
from mjjoint_reference.joint.inertial import SLINCH_KG
from tests.helpers import DATA

OMEGA, DAMPING = 2 * math.pi * 50.0, 3.0


def _oscillator(_t, y, _row):
    return np.array([y[1], -OMEGA**2 * y[0] - 2 * DAMPING * y[1]])


def _joint():
    obj = json.loads((DATA / "c7t1_paper.json").read_text(encoding="utf-8"))
    obj["inertial"] = {"mass": 0.2132325 / SLINCH_KG, "inertia": 0.00022 / (SLINCH_KG * 0.0254**2),
                       "com": [-0.6792, -0.5085]}
    return load_joint(obj)


def _two_rows(duration: float) -> Loads:
    ramp = load_loads(DATA / "loads_ramp.csv")
    return Loads(np.array([0.0, duration]), ramp.F13[:2], ramp.F23[:2], ramp.M3[:2])


def test_stiffest_frequency_of_a_damped_oscillator_by_hand():
    # eigenvalues -c ± i sqrt(w^2 - c^2): |lambda| = w, so the frequency is w / 2 pi = 50 Hz
    assert stiffest_frequency(_oscillator, 0.0, np.array([0.01, 0.0]), np.zeros(1)) == pytest.approx(50.0, rel=1e-6)


def test_a_million_second_history_is_refused_at_once_with_the_limit():
    with pytest.raises(InputError, match=r"field 't'.*at most 20000 periods.*Hz at row 0.*got '1e\+06 s'"):
        solve_dynamic(_joint(), _two_rows(1e6))


def test_the_limit_is_the_stated_number_of_periods(monkeypatch):
    joint = _joint()
    with pytest.raises(InputError) as err:
        solve_dynamic(joint, _two_rows(1e6))
    seconds = float(str(err.value).split("at most ")[2].split(" s")[0])  # "at most <T> s" after the periods
    frequency = PERIODS_LIMIT / seconds
    assert 100.0 < frequency < 1e4  # a vertebra on its ligaments: hundreds of Hz
    monkeypatch.setattr(dynamic, "PERIODS_LIMIT", 1e12)
    monkeypatch.setattr(dynamic, "PERIODS_WARN", 0.5 * 0.002 * frequency)  # half the periods of a 2 ms history
    with pytest.warns(RuntimeWarning, match="expect a long run"):
        history = solve_dynamic(joint, _two_rows(0.002))
    assert history.failure is None and len(history.steps) == 2


@pytest.mark.slow
def test_progress_hears_of_the_time_reached_inside_a_long_interval(monkeypatch):
    monkeypatch.setattr(dynamic, "PROGRESS_INTERVAL", 0.0)
    seen = []
    dynamic.integrate_rows(_oscillator, np.array([0.01, 0.0]), np.array([0.0, 0.2]), np.zeros((2, 1)),
                           rotation=lambda yy: 0.0, what="x", cause="", method="Radau", rtol=1e-8, atol=1e-12,
                           on_row=lambda *a: None, progress=seen.append)
    inside = [v for v in seen if 1.0 < v < 2.0]
    assert len(inside) > 5 and inside == sorted(inside) and seen[-1] == 2
