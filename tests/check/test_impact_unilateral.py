"""Judging an impact run whose facets open (mjjoint/check/impact.py): over the run, and away from the reference's
openings and closings."""

from __future__ import annotations

import numpy as np
import pytest

from mjjoint.check.compare import BOUNDS, EVENT_WINDOW_S
from mjjoint.check.impact import bound_for, compare_impact

FLOORS = {"force": 1.0, "moment": 1.0, "accel": 1.0, "angle": 1.0, "length": 1.0, "rate": 1.0, "ang_accel": 1.0}


def _runs(blip: float):
    """A 100 N ramp over 0.1 s in rows 0.5 ms apart; the engine off by 1e-6 of it everywhere and by ``blip`` at the
    row 0.5 ms after the instant 0.05 s."""
    t = np.arange(201) * 5e-4
    ref = {"t": t, "Fz": 1000.0 * t}
    eng = {"t": t, "Fz": ref["Fz"] + 1e-4}
    eng["Fz"][101] += blip
    return eng, ref


def test_a_deviation_inside_the_window_counts_over_the_run_only():
    eng, ref = _runs(0.05)  # 5e-4 of the range: within 1e-3 over the run, but not within 1e-4
    bound, away = bound_for({"levels": []}, "unilateral"), BOUNDS["dynamic_unilateral_away"]
    plain = compare_impact(eng, ref, away, FLOORS)
    assert not plain["pass"]
    judged = compare_impact(eng, ref, bound, FLOORS, instants=[0.05], away_bound=away)
    col = judged["columns"]["Fz"]
    assert judged["pass"] and col["relative"] == pytest.approx(5.01e-4, rel=1e-9)
    assert col["away"] == pytest.approx(1e-6, rel=1e-9)
    assert judged["away"]["window_s"] == EVENT_WINDOW_S
    assert 201 - 5 <= judged["away"]["rows"] <= 201 - 3  # ±1 ms of rows 0.5 ms apart
    moved = compare_impact(eng, ref, bound, FLOORS, instants=[0.02], away_bound=away)  # the blip is away from it
    assert not moved["pass"] and moved["columns"]["Fz"]["away"] == pytest.approx(5.01e-4, rel=1e-9)


def test_over_the_run_the_unilateral_bound_still_holds():
    eng, ref = _runs(0.2)  # 2e-3 of the range
    judged = compare_impact(eng, ref, BOUNDS["dynamic_unilateral"], FLOORS, instants=[0.05],
                            away_bound=BOUNDS["dynamic_unilateral_away"])
    assert not judged["pass"] and judged["columns"]["Fz"]["away"] < 1e-4
