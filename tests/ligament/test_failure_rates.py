"""Mattucci's failure points at three rates: the transcription against the curves, and the rate calibration."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mjjoint.errors import InputError
from mjjoint.validation.data import load_ligament_curves
from mjjoint.validation.failure_rates import RateCalibration, calibrate, load_failure_points, rate_factor


@pytest.fixture(scope="module")
def points():
    return load_failure_points()


def test_quasi_static_failure_forces_are_the_curves_peaks(points):
    # two transcriptions of one experiment from two different files of the source: the sheets' failure force and
    # the peak of the specimen's full curve
    peaks = {(c.ligament, c.specimen, c.side, c.level): float(c.force.max()) for c in load_ligament_curves(full=True)}
    qs = [p for p in points if p.rate == "quasi_static"]
    matched = [(p.force, peaks[k]) for p in qs if (k := (p.ligament, p.specimen, p.side, p.level)) in peaks]
    assert len(matched) >= 80
    sheet, curve = np.array(matched).T
    assert np.max(np.abs(sheet - curve)) < 3.0  # N; 75 of 81 to 0.5 N (README)
    assert np.sum(np.abs(sheet - curve) <= 0.5) >= 75


def test_rates_and_counts(points):
    for p in points:
        assert p.force > 0.0 and p.elongation > 0.0
        assert math.isnan(p.strain_rate) or p.strain_rate in (0.5, 20.0, 150.0, 152.0, 153.0, 154.0, 250.0)
    cal = calibrate(points)
    assert isinstance(cal["anterior_longitudinal"], str) and isinstance(cal["capsular"], str)  # no medium-rate file
    for lig in ("interspinous", "ligamentum_flavum", "posterior_longitudinal"):
        c = cal[lig]
        assert isinstance(c, RateCalibration) and c.counts["medium"] >= 12


def test_calibration_reproduces_the_medium_mean_and_predicts_high(points):
    for c in calibrate(points).values():
        if isinstance(c, str):
            continue
        s_med = rate_factor(c.rates["medium"], c.beta, c.rates["quasi_static"])
        assert float(s_med) * c.mean_force["quasi_static"] == pytest.approx(c.mean_force["medium"], rel=1e-12)
        high = c.as_dict()["high"]
        assert high["role"] == "prediction"
        assert high["gap_N"] == pytest.approx(c.predicted_high_force - c.mean_force["high"])


def test_rate_factor_is_one_at_and_below_the_reference_rate():
    np.testing.assert_array_equal(rate_factor([0.0, 0.1, 0.5], 0.2, 0.5), [1.0, 1.0, 1.0])
    assert float(rate_factor(0.5 * math.e, 0.2, 0.5)) == pytest.approx(1.2)


def test_bad_rate_names_file_and_line(tmp_path):
    path = tmp_path / "points.csv"
    path.write_text("ligament,rate,specimen,side,level,strain_rate_per_s,failure_force_N,failure_elongation_mm\n"
                    "capsular,fast,S1,A,C3-C4,20,100,3\n", encoding="utf-8")
    with pytest.raises(InputError, match="rate"):
        load_failure_points(path)
