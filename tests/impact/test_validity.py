"""Range warnings and the validity horizon of impact runs (mjjoint/impact/validity.py, report.summary)."""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import pytest

from mjjoint.engine.scene import Scene
from mjjoint.impact.failure import failure_force
from mjjoint.impact.pulse import Pulse
from mjjoint.impact.report import WHOLE_RUN_NOTE, summary
from mjjoint.impact.run import RangeWarning, run_impact
from mjjoint.impact.validity import HORIZON_KINDS, LEVEL_ROTATION_LIMIT_DEG, ValidityTracker
from mjjoint.resources import data_path, scene_path

ALL = "anterior_longitudinal_ligament"
"""An Eq 2.1 element of the component model at every level (the P.L.L.s follow their laws through failure)."""


@pytest.fixture(scope="module")
def physio() -> Scene:
    scene = Scene(str(scene_path("head_neck_physio.xml")))
    scene.reset()
    return scene


def _rest_states(scene: Scene):
    import mujoco
    mujoco.mj_forward(scene.model, scene.data)
    return scene.states(native_laws=True)


def test_each_kind_is_reported_once_per_channel_with_its_first_time_value_and_limit(physio):
    """Synthetic rows from the rest state: an A.L.L. component past its data and its rising branch, an arch past
    its failure force, a level turned past the rotation limit."""
    tracker = ValidityTracker(physio)
    rest = _rest_states(physio)
    tracker.observe(0.0, rest)
    at_rest = tracker.validity().notes  # any: components slack at rest, below the tested range's 0 (MODEL.md §5)
    assert all(n.kind == "untested" and n.value < n.limit == 0.0 for n in at_rest)
    assert tracker.validity().valid_until is None
    level = physio.levels[4]  # C3-C4: its own A.L.L. fit
    j = [e.name for e in level.joint.elements].index(ALL)
    hi_tested = level.joint.elements[j].tested_range[1]
    hi_branch = level.laws.hi[2 * j]  # its x channel (component model)
    assert hi_tested < hi_branch
    rows = []
    for t, x in ((0.010, 0.5 * (hi_tested + hi_branch)), (0.020, 1.1 * hi_branch), (0.030, 1.5 * hi_branch)):
        states = list(rest)
        defl = rest[4].deflection.copy()
        defl[j, 0] = x
        states[4] = dataclasses.replace(rest[4], deflection=defl)
        rows.append((t, states))
    arch = [e.name for e in physio.levels[2].joint.elements].index("posterior_arch_ligaments")
    limit = failure_force("posterior_arch_ligaments", "C5-C6",  # the level's own capsules not in the group's sum
                          level_elements=[e.name for e in physio.levels[2].joint.elements]).force_N
    forces = rest[2].forces.copy()
    forces[arch] *= 1.2 * limit / np.hypot(*forces[arch])
    rows[2][1][2] = dataclasses.replace(rest[2], forces=forces)
    rows[2][1][0] = dataclasses.replace(rest[0], gamma=rest[0].gamma + math.radians(LEVEL_ROTATION_LIMIT_DEG + 1))
    for t, states in rows:
        tracker.observe(t, states)
    v = tracker.validity()
    by = {(n.kind, n.subject): n for n in v.notes}
    untested = by[("untested", f"C3-C4.{ALL}.x")]
    assert (untested.time, untested.limit, untested.count, untested.steps) == (0.010, hi_tested, 3, 4)
    assert untested.value == pytest.approx(0.5 * (hi_tested + hi_branch))
    off = by[("off_branch", f"C3-C4.{ALL}.x")]
    assert (off.time, off.limit, off.count) == (0.020, hi_branch, 2)  # the first time, not the largest value
    failure = by[("failure", "C5-C6.posterior_arch_ligaments")]
    assert failure.time == 0.030 and failure.value == pytest.approx(1.2 * limit) and failure.limit == limit
    rotation = by[("rotation", "C7-T1.rotation")]
    assert rotation.value == pytest.approx(LEVEL_ROTATION_LIMIT_DEG + 1) and rotation.limit == 30.0
    assert len(v.notes) == 4 + len(at_rest) and v.notes == sorted(v.notes, key=lambda n: n.time)
    assert v.valid_until == 0.020 and v.limited_by() is off  # past the tested range alone is no horizon
    assert set(HORIZON_KINDS) == {"off_branch", "failure", "failed", "rotation", "extrapolated"}


def _hard_pulse() -> Pulse:
    t = np.linspace(0.0, 0.02, 41)
    ramp = np.clip(t / 0.01, 0.0, 1.0)
    return Pulse(t, -40 * 9.80665 * ramp, np.zeros_like(t), np.zeros_like(t))


def test_a_hard_pulse_ends_the_horizon_and_the_summary_keeps_the_peaks_before_it():
    """40 g in 10 ms on the paper's head-neck scene: its arch ligaments pass their failure forces at 10 ms
    (measured); the results are the rows before, the whole run's peaks are kept apart and flagged."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = run_impact(Scene(str(scene_path("head_neck.xml"))), _hard_pulse())
    lines = [str(w.message) for w in caught if issubclass(w.category, RangeWarning)]
    assert any("valid until t = 0.01 s" in ln and "details: --verbose" in ln for ln in lines)
    c, until = r.columns, r.validity.valid_until
    assert until == pytest.approx(0.01) and r.validity.limited_by().kind == "failure"
    k = int(np.count_nonzero(c["t"] < until))
    assert 0 < k < c["t"].size
    s = summary(r, scene="", pulse="", corridors=None, assumptions=["x"])
    assert s["validity"]["valid_until_s"] == until and not s["validity"]["valid_to_the_end"]
    assert s["results_until_s"] == c["t"][k - 1] < until
    assert s["head"]["rotation_peak_deg"] == pytest.approx(float(np.max(np.abs(c["head_rot_deg"][:k]))))
    whole = s["whole_run_not_results"]
    assert whole["note"] == WHOLE_RUN_NOTE and whole["head"]["rotation_peak_deg"] > s["head"]["rotation_peak_deg"]
    assert whole["head"]["rotation_peak_deg"] == pytest.approx(float(np.max(np.abs(c["head_rot_deg"]))))
    assert min(e["margin"] for lv in s["element_margins"]["levels"].values() for e in lv.values()
               if e.get("margin") is not None) > 1.0  # before the horizon no ligament is past its failure force
    assert whole["element_margins"]["lowest"]["margin"] < 1.0
    kinds = {w["kind"] for w in s["warnings"] if "kind" in w}
    assert "failure" in kinds and all({"time", "value", "limit", "unit"} <= set(w) for w in s["warnings"]
                                      if "kind" in w)


def test_a_run_inside_the_range_is_valid_to_its_end():
    t = np.linspace(0.0, 0.005, 11)
    r = run_impact(Scene(str(scene_path("head_neck.xml"))), Pulse(t, np.zeros_like(t), np.zeros_like(t),
                                                                   np.zeros_like(t)))
    s = summary(r, scene="", pulse="", corridors=None, assumptions=["x"])
    # at rest the P.L.L. and arch components lie below the tested range's 0 (MODEL.md §5, E14): warned, no horizon
    assert {n.kind for n in r.validity.notes} == {"untested"} and all(n.time == 0.0 for n in r.validity.notes)
    assert s["validity"]["valid_to_the_end"] and s["whole_run_not_results"] is None
    assert s["validity"]["valid_until_s"] == s["results_until_s"] == pytest.approx(0.005)


def test_each_end_of_a_tested_range_is_reported_apart(physio):
    """C7-T1's A.L.L. x component below its tested range (slack, MODEL.md §5), then past its upper end: each
    crossing has its own note (its time, value and limit), as in the reference's range checks."""
    tracker = ValidityTracker(physio)
    rest = _rest_states(physio)
    level = physio.levels[0]
    j = [e.name for e in level.joint.elements].index(ALL)
    lo, hi = level.joint.elements[j].tested_range
    rows = []
    for x in (lo - 1e-5, hi * 1.01):
        states = list(rest)
        defl = rest[0].deflection.copy()
        defl[j, 0] = x
        states[0] = dataclasses.replace(rest[0], deflection=defl)
        rows.append(states)
    tracker.observe(0.0, rows[0])
    tracker.observe(0.01, rows[1])
    notes = [n for n in tracker.validity().notes if n.subject == f"C7-T1.{ALL}.x"]
    assert [(n.kind, n.time, n.limit, n.count) for n in notes] == [("untested", 0.0, lo, 1),
                                                                   ("untested", 0.01, hi, 1)]
    assert notes[1].value == pytest.approx(hi * 1.01)


def test_a_diverged_run_without_a_horizon_is_valid_until_its_stop(monkeypatch):
    """A run stopped as diverged is not "valid to the end": its horizon is the stop time, limited by kind
    'diverged' (before, valid_to_the_end was true beside "diverged": true). The stop is forced by lowering the
    acceleration limit (:data:`mjjoint.impact.run.DIVERGED_ACCELERATION_G`) between the head's accelerations before
    and at 2 ms of a ramp."""
    import mjjoint.impact.run as run

    pulse = Pulse(np.linspace(0.0, 0.004, 9), np.linspace(0.0, -50.0, 9), np.zeros(9), np.zeros(9))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        free = run.run_impact(Scene(str(scene_path("head_neck.xml"))), pulse).columns
        a_g = np.hypot(free["head_ax"], free["head_az"]) / run.STANDARD_GRAVITY
        k = int(np.searchsorted(free["t"], 0.002 - 1e-12))
        assert a_g[k] > a_g[:k].max()  # the ramp: the head's acceleration first exceeds its earlier peak there
        monkeypatch.setattr(run, "DIVERGED_ACCELERATION_G", 0.5 * (a_g[k] + a_g[:k].max()))
        r = run.run_impact(Scene(str(scene_path("head_neck.xml"))), pulse)
    assert r.diverged and r.stopped_at == pytest.approx(0.002) and r.columns["t"][-1] < 0.002
    v = r.validity.as_json(float(r.columns["t"][-1]))
    assert not v["valid_to_the_end"] and v["valid_until_s"] == pytest.approx(0.002)
    assert v["limited_by"]["kind"] == "diverged" and "head acceleration" in v["limited_by"]["text"]
    assert "diverged" in r.validity.summary_line()


def _mislabelled_nbdl(tmp_path):
    """The shipped NBDL 15 g pulse with its g-valued numbers labelled m/s²: a 2.97 g pulse (issue 20's case; its
    "0.15 g" is the sled's nominal 15 g read as m/s², the T1 pulse itself peaks at 29.2 g)."""
    from mjjoint.impact.report import NBDL_PULSE

    text = data_path(NBDL_PULSE).read_text(encoding="utf-8")
    path = tmp_path / "nbdl_in_m_s2.csv"
    path.write_text(text.replace("# units: t=ms ax=g az=g theta=deg", "# units: t=ms ax=m/s2 az=m/s2 theta=deg"))
    return path


@pytest.mark.slow
def test_the_c0_c2_hinge_beyond_its_tests_ends_the_horizon_at_its_first_exceedance(tmp_path, capsys):
    """The mislabelled pulse folds the head onto the extrapolated hinge: C0-C2 first exceeds its 2 N m at 185.5 ms
    (its peak is later; 186.5 ms with the pulse's az of the opposite sign, before the shipped az became SAE-downward,
    mjjoint/data/neck/nbdl_15g/README.md); that is the horizon, and the pulse's implausible peak is noticed with its
    units."""
    import json

    from mjjoint.cli.app import main

    code = main(["impact", str(scene_path("head_neck.xml")), "--pulse", str(_mislabelled_nbdl(tmp_path)),
                 "--duration", "0.2", "--json"])
    assert code == 0
    captured = capsys.readouterr()
    info = json.loads(captured.out)
    v = info["validity"]
    assert not v["valid_to_the_end"] and v["limited_by"]["kind"] == "extrapolated"
    assert v["limited_by"]["subject"] == "C0-C2 moment" and v["valid_until_s"] == pytest.approx(0.1855)
    assert 2.0 < v["limited_by"]["value"] < 2.5  # the moment at the first exceedance, not the peak
    assert info["results_until_s"] < 0.1855
    assert "29.16 m/s2" in captured.err and "2.97 g" in captured.err and "implausibly low" in captured.err


def test_the_summary_states_the_extrapolated_elements_before_the_horizon():
    from mjjoint.impact.report import summary as make_summary

    t = np.linspace(0.0, 0.004, 5)  # the muscled neck: its A.L.L. components shortened at rest by the muscles
    result = run_impact(Scene(str(scene_path("head_neck_muscle.xml"))), Pulse(t, 0 * t, 0 * t, 0 * t), duration=0.004)
    entry = make_summary(result, scene="muscle", pulse="still", corridors=None)["validity"][
        "extrapolated_before_horizon"]
    untested = [n for n in result.validity.notes if n.kind == "untested"]
    assert entry["count"] == len(untested) > 0 and entry["subjects"] == [n.subject for n in untested]


def test_the_nbdl_pulse_read_in_its_own_units_is_plausible():
    from mjjoint.impact.pulse import implausible_peak, read_pulse
    from mjjoint.impact.report import NBDL_PULSE

    assert implausible_peak(read_pulse(data_path(NBDL_PULSE))) is None


def test_a_ligament_stretched_faster_than_its_law_stands_for_is_warned_with_its_peak_not_a_horizon(physio):
    """The P.L.L.s follow their laws through failure with a rate factor. In the shipped scene the velocity term is
    off, so the plugin runs their quasi-static law: a strain rate beyond its 0.5 /s is warned. With the velocity
    term on, the limit is the factor's calibration, the tests' 20 /s. The summary states each one's peak before the
    horizon."""
    from mjjoint.law.failure import RATE_CALIBRATED_UP_TO
    from mjjoint.scene import params

    rest = _rest_states(physio)
    level = physio.levels[0]
    j = [e.name for e in level.joint.elements].index("posterior_longitudinal_ligament")
    tendon = level.tendons[j]
    l0 = physio.model.tendon_user[tendon, params.U["L0"]]
    for velocity_on, limit, says in ((False, 0.5, "velocity term is off"), (True, RATE_CALIBRATED_UP_TO, "medium")):
        saved = [lv.joint for lv in physio.levels]
        try:
            for lv in physio.levels:
                lv.joint = dataclasses.replace(lv.joint, velocity_enabled=velocity_on)
            tracker = ValidityTracker(physio)
        finally:
            for lv, joint in zip(physio.levels, saved, strict=True):
                lv.joint = joint
        for t, rate in ((0.01, 0.2 * limit), (0.02, 2.0 * limit), (0.03, 7.0 * limit), (0.04, 3.0 * limit)):
            physio.data.ten_velocity[:] = 0.0
            physio.data.ten_velocity[tendon] = rate * l0
            tracker.observe(t, rest)
        note = next(n for n in tracker.validity().notes if n.kind == "untested_rate")
        assert note.subject == "C7-T1.posterior_longitudinal_ligament" and note.limit == pytest.approx(limit)
        assert (note.time, note.count) == (0.02, 3) and note.value == pytest.approx(2.0 * limit)
        assert says in note and "untested_rate" not in HORIZON_KINDS and tracker.validity().valid_until is None
        validity = tracker.validity()
        rates = validity.as_json(0.04)["ligament_strain_rates"]
        assert rates["velocity_term"] is velocity_on
        peak = rates["peaks_before_horizon"]["C7-T1.posterior_longitudinal_ligament"]
        assert peak == {"peak_per_s": pytest.approx(7.0 * limit), "time_s": 0.03, "limit_per_s": pytest.approx(limit)}
        validity.valid_until = 0.025  # a horizon before the peak: the peak before it
        assert validity.as_json(0.04)["ligament_strain_rates"]["peaks_before_horizon"][
            "C7-T1.posterior_longitudinal_ligament"]["peak_per_s"] == pytest.approx(2.0 * limit)
    physio.data.ten_velocity[:] = 0.0


def test_the_rate_factors_calibrated_span_is_the_tests_medium_rate():
    from mjjoint.law.failure import RATE_CALIBRATED_UP_TO
    from mjjoint.validation.failure_rates import RateCalibration, calibrate

    rates = {lig: cal.rates["medium"] for lig, cal in calibrate().items() if isinstance(cal, RateCalibration)}
    assert len(rates) == 3 and set(rates.values()) == {RATE_CALIBRATED_UP_TO}
