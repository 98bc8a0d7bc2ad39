"""Fitting the ligament law through failure (MODEL.md §18); shipped per-level laws fitted on Mattucci's curves."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mjjoint.errors import InputError
from mjjoint.law.failure import FailureLaw, load_failure_law
from mjjoint.ligament.failure_fit import characteristic_law, fit_curve, law_of, shape_of
from mjjoint.resources import data_path
from mjjoint.validation import failure_laws
from mjjoint.validation.arc_corridor import ligament_corridor
from mjjoint.validation.elements import MIN_SPECIMENS, POOLED
from tests.recorded_versions import on_recorded_versions

REFIT_FORCE_TOL = 1e-4
"""A refit's force along its curves on versions other than the recorded ones, relative to the group's peak force:
two optimisers' stopping points in a flat valley (parameters 2e-5 apart measured on scipy 1.15), far below the
fit's own residual and the corridors' widths."""

TRUE = FailureLaw(0.0012, 9.0e4, 0.0034, 9.0e4 * 0.0028, 0.0046, 9.0e4 * 0.0028 + 0.5 * 9.0e4 * 0.0012, 0.0018)


def test_fit_recovers_a_law_from_its_noisy_pull():
    x = np.linspace(0.0, 0.014, 700)
    noise = np.random.default_rng(7).normal(0.0, 2.0, x.size)
    fit = fit_curve(x, TRUE.force(x, x) + noise)
    got = fit.law
    assert got.failure_deflection == pytest.approx(TRUE.failure_deflection, abs=1e-4)
    assert got.failure_force == pytest.approx(TRUE.failure_force, abs=8.0)  # the peak of a noisy record
    assert got.stiffness == pytest.approx(TRUE.stiffness, rel=0.05)
    assert got.yield_deflection == pytest.approx(TRUE.yield_deflection, abs=1.5e-4)
    assert got.decay == pytest.approx(TRUE.decay, rel=0.05)
    assert fit.rms == pytest.approx(2.0, rel=0.3)


SLOPED = law_of(0.0046, 320.0, (0.4, 0.6, 0.5, 0.0018, 0.3))
"""A law whose toe starts at 0.3 k."""


def test_fit_recovers_a_toe_slope_from_a_noisy_pull_and_holds_it_at_zero_unless_asked():
    x = np.linspace(0.0, 0.014, 700)
    noisy = SLOPED.force(x, x) + np.random.default_rng(11).normal(0.0, 2.0, x.size)
    sloped = fit_curve(x, noisy, toe_slope=True)
    assert sloped.law.toe_stiffness == pytest.approx(SLOPED.toe_stiffness, rel=0.15)
    assert sloped.law.stiffness == pytest.approx(SLOPED.stiffness, rel=0.05)
    assert sloped.rms == pytest.approx(2.0, rel=0.3)
    flat = fit_curve(x, noisy)
    assert flat.law.toe_stiffness == 0.0 and flat.rms > sloped.rms


def test_shape_round_trip_and_mean_of_two():
    shape = shape_of(TRUE)
    back = law_of(TRUE.failure_deflection, TRUE.failure_force, shape)
    np.testing.assert_allclose(back.parameters(), TRUE.parameters(), rtol=1e-12)
    again = law_of(SLOPED.failure_deflection, SLOPED.failure_force, shape_of(SLOPED))
    np.testing.assert_allclose(again.parameters(), SLOPED.parameters(), rtol=1e-12)
    assert again.toe_stiffness == pytest.approx(SLOPED.toe_stiffness, rel=1e-12)
    x = np.linspace(0.0, 0.012, 400)
    other = law_of(0.0056, 330.0, shape)
    both = characteristic_law([fit_curve(x, TRUE.force(x, x)), fit_curve(x, other.force(x, x))])
    assert both.failure_deflection == pytest.approx(0.5 * (0.0046 + 0.0056), abs=5e-5)


def test_curve_without_a_positive_peak_is_refused():
    with pytest.raises(InputError):
        fit_curve(np.linspace(0, 0.01, 50), -np.ones(50))


@pytest.fixture(scope="module")
def shipped():
    return json.loads(data_path(failure_laws.LAWS_FILE).read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def groups():
    return failure_laws.curves_by_group()


@pytest.mark.slow
@pytest.mark.versions
def test_shipped_laws_load_and_match_a_refit(shipped, groups):
    path = data_path(failure_laws.LAWS_FILE)
    assert {lig: set(levels) for lig, levels in shipped["laws"].items()} == \
        {lig: set(levels) for lig, levels in groups.items()}
    lig, lv = "capsular", "C7-T1"  # a level fit of its own (6 curves); refitting all groups is the build's job
    entry = shipped["laws"][lig][lv]
    assert entry["fitted_on"] == "level" and len(groups[lig][lv]) == len(entry["curves"])
    refit, _ = failure_laws.fit_group(groups[lig][lv])
    law = FailureLaw.from_fields(entry)
    if on_recorded_versions():
        np.testing.assert_allclose(refit.parameters(), law.parameters(), rtol=1e-6)
    else:  # another scipy's least_squares stops elsewhere in the fit's flat valley: the laws' forces must agree
        peak = max(float(np.max(f)) for _, _, f in groups[lig][lv])
        for _, x, _ in groups[lig][lv]:
            np.testing.assert_allclose(refit.force(x, x), law.force(x, x), rtol=0, atol=REFIT_FORCE_TOL * peak)
    for lig_, levels in shipped["laws"].items():
        for lv_, e in levels.items():
            law = FailureLaw.from_fields(e, f"laws.{lig_}.{lv_}.", str(path))
            assert (e["fitted_on"] == "level") == (len(groups[lig_][lv_]) >= failure_laws.MIN_LEVEL_CURVES)
            assert e["check"]["failure"]["within_range"]
            assert law.failure_force > law.yield_force > 0.0


def test_recorded_checks_are_the_checks_of_the_laws(shipped, groups):
    for lig, levels in shipped["laws"].items():
        for lv, e in levels.items():
            law = FailureLaw.from_fields(e)
            pooled = [(f"{label} {v}", x, f) for v in sorted(groups[lig]) for label, x, f in groups[lig][v]]
            own = e["fitted_on"] == "level"
            arc = ligament_corridor(lig, lv if own else POOLED)
            assert failure_laws.check_law(law, groups[lig][lv] if own else pooled, arc) == e["check"]


def test_every_law_with_a_corridor_is_judged_on_it(shipped, groups):
    """A law whose curves number 3 or more has its ARCGen check; one with fewer (2 at its level) has none."""
    for lig, levels in shipped["laws"].items():
        for lv, e in levels.items():
            n = len(groups[lig][lv]) if e["fitted_on"] == "level" else sum(map(len, groups[lig].values()))
            assert ("arcgen_corridor" in e["check"]) == (n >= MIN_SPECIMENS), (lig, lv)


def test_the_shipped_p_l_l_laws_lie_inside_their_arcgen_corridors_up_to_failure(shipped):
    """The laws the neck ships through failure: every point up to failure and the failure point inside (MODEL.md
    §18). With the toe rule every law with a corridor lies inside it, the flavum's and the interspinous's too."""
    for lv, e in shipped["laws"]["posterior_longitudinal"].items():
        a = e["check"]["arcgen_corridor"]
        assert a["inside"] == a["points"] > 5 and a["failure_point"]["inside"], lv
    outside = {(lig, lv): e["check"]["arcgen_corridor"]["outside_at_mm"] for lig, levels in shipped["laws"].items()
               for lv, e in levels.items() if "arcgen_corridor" in e["check"]
               and e["check"]["arcgen_corridor"]["outside_at_mm"]}
    assert outside == {}


def test_the_toe_gains_its_initial_slope_only_where_the_zero_slope_law_leaves_its_corridor(shipped, groups):
    """The toe rule (mjjoint.validation.failure_laws.fit_and_check): each entry's record against a refit of the
    zero-slope law's check; the slope is kept only where it puts fewer points outside."""
    sloped = []
    for lig, levels in shipped["laws"].items():
        for lv, e in levels.items():
            toe, law = e["toe"], FailureLaw.from_fields(e)
            assert (law.toe_stiffness > 0.0) == toe["initial_slope"], (lig, lv)
            if toe["initial_slope"]:
                assert toe["initial_slope_outside"] < toe["zero_slope_outside"]
                assert e["check"]["arcgen_corridor"]["points"] - e["check"]["arcgen_corridor"]["inside"] == \
                    toe["initial_slope_outside"]
                sloped.append((lig, lv))
            elif toe["zero_slope_outside"]:
                assert toe["initial_slope_outside"] >= toe["zero_slope_outside"]
    assert sorted(sloped) == [("interspinous", "C7-T1"), ("ligamentum_flavum", "C2-C3"), ("ligamentum_flavum", "C3-C4"),
                              ("ligamentum_flavum", "C5-C6"), ("ligamentum_flavum", "C6-C7"),
                              ("ligamentum_flavum", "C7-T1")]
    lig, lv = "ligamentum_flavum", "C3-C4"  # a level fit whose flat toe leaves the corridor: both fits redone here
    arc = ligament_corridor(lig, lv)
    flat, _ = failure_laws.fit_group(groups[lig][lv])
    law, _, toe = failure_laws.fit_and_check(groups[lig][lv], arc)
    assert failure_laws.check_law(flat, groups[lig][lv], arc)["arcgen_corridor"]["outside_at_mm"] == [0.25, 0.5]
    assert toe == shipped["laws"][lig][lv]["toe"] and law.toe_stiffness > 0.0
    assert failure_laws.check_law(law, groups[lig][lv], arc)["arcgen_corridor"]["outside_at_mm"] == []


def test_a_bounded_refit_keeps_inside_its_corridor_where_the_unbounded_one_does_not(groups):
    """The bounds matter: the C3-C4 flavum refitted with its toe slope but without the corridor as bounds keeps its
    slope at 0 (the least squares on the mean curve), and so its two points outside."""
    lig, lv = "ligamentum_flavum", "C3-C4"
    arc = ligament_corridor(lig, lv)
    free, _ = failure_laws.fit_group(groups[lig][lv], toe_slope=True)
    assert free.toe_stiffness < 1e-3 * free.stiffness
    assert len(failure_laws.check_law(free, groups[lig][lv], arc)["arcgen_corridor"]["outside_at_mm"]) == 2


def test_every_law_is_judged_at_the_high_rate_on_its_own_levels_corridor_or_the_pooled_one(shipped):
    """The high-rate check (the rate factor's prediction; the A.L.L.'s and the capsules' laws, without one, as they
    are): each law at its ligament's high-rate tests' strain rate on the high-rate curves' ARCGen corridor of its
    level (a law of its own) or of every level (a pooled law); none where that corridor is not shipped (fewer than 3
    curves); the record is that check of the shipped law."""
    from mjjoint.validation.arc_corridor import HIGH_RATE, corridor_path
    from mjjoint.validation.failure_rates import high_rate_of

    judged = 0
    for lig, levels in shipped["laws"].items():
        for lv, e in levels.items():
            group = lv if e["fitted_on"] == "level" else POOLED
            assert ("high_rate" in e) == corridor_path(lig, group, HIGH_RATE).is_file(), (lig, lv)
            if "high_rate" not in e:
                continue
            h = e["high_rate"]
            assert h["file"] == f"{lig}_{group}_high_rate.csv" and h["strain_rate_per_s"] == high_rate_of(lig)
            law = FailureLaw.from_fields(e)
            assert failure_laws.high_rate_check(law, lig, lv, e["fitted_on"], h["strain_rate_per_s"]) == h
            judged += 1
    assert judged == 25


def test_the_rate_factor_over_predicts_the_high_rate_pll_curves():
    """The gap stated in numbers (MODEL.md §18, "Rate"): at 150 /s the C3-C4 P.L.L. law carries more than its level's
    high-rate corridor everywhere up to its failure, and peaks 1.75x above that corridor's characteristic average."""
    e = json.loads(data_path(failure_laws.LAWS_FILE).read_text(encoding="utf-8"))["laws"]["posterior_longitudinal"]
    h = e["C3-C4"]["high_rate"]
    assert h["inside"] == 0 and h["points"] == 12
    law = FailureLaw.from_fields(e["C3-C4"])
    arc = ligament_corridor("posterior_longitudinal", "C3-C4", "high_rate")
    peak = float(law.force(law.failure_deflection, 0.0, h["strain_rate_per_s"]))
    assert peak / float(arc.average[:, 1].max()) == pytest.approx(1.75, abs=0.01)


def test_a_shipped_law_from_a_file_key(tmp_path, shipped):
    path = tmp_path / "laws.json"
    entry = dict(shipped["laws"]["anterior_longitudinal"]["C7-T1"], stiffness_N_per_m=-1.0)
    path.write_text(json.dumps({"ALL": entry}), encoding="utf-8")
    with pytest.raises(InputError, match="stiffness_N_per_m"):
        load_failure_law(path, "ALL")


def test_shipped_rate_sensitivities_are_the_calibrated_ones(shipped):
    from mjjoint.validation.failure_rates import RateCalibration, calibrate

    cal = calibrate()
    for lig, levels in shipped["laws"].items():
        c = cal[lig]
        want = c.beta if isinstance(c, RateCalibration) else 0.0
        assert all(e["rate_sensitivity"] == want for e in levels.values())
