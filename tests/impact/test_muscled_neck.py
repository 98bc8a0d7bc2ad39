"""The muscled head–neck scene in impact runs: its start, its rest, the reflex's delay line, and the dynamic
reference with the muscles (mjjoint/impact/muscle_control.py, docs/CHAIN.md §10)."""

from __future__ import annotations

import numpy as np
import pytest

from mjjoint.check.compare import BOUNDS
from mjjoint.check.impact import column_floors, compare_impact, head_neck_description, reference_impact
from mjjoint.engine.scene import Scene
from mjjoint.impact.muscle_control import START_STEP, MuscleControl, start_path
from mjjoint.impact.pulse import read_pulse
from mjjoint.impact.report import NBDL_PULSE
from mjjoint.impact.run import DEFAULT_SETTING, run_impact
from mjjoint.resources import data_path, scene_path
from mjjoint.scene.muscles import MUSCLE_CONTROL


def _rest_pulse(path, seconds: float):
    rows = "\n".join(f"{t:g},0,0,0" for t in np.arange(0.0, seconds * 1e3 + 0.5, 1.0))
    path.write_text("# units: t=ms ax=g az=g theta=deg\nt,ax,az,theta\n" + rows + "\n")
    return read_pulse(path)


@pytest.fixture()
def scene() -> Scene:
    return Scene(str(scene_path("head_neck_muscle.xml")))


def test_the_start_is_stable_and_the_head_upright(scene, tmp_path):
    result = run_impact(scene, _rest_pulse(tmp_path / "rest.csv", 0.1), timestep=DEFAULT_SETTING.timestep,
                        step_safety=DEFAULT_SETTING.safety)
    assert result.start_omega2 > 0.0  # the passive physiological neck's: -27.4 1/s^2
    c = result.columns
    assert abs(c["c0c1_rot_deg"][0]) < 2.0 and abs(c["c1c2_rot_deg"][0]) < 2.0
    assert np.max(np.abs(c["head_rot_deg"])) < 1e-3
    assert not any(n.kind == "unstable_start" for n in result.warnings)


@pytest.mark.slow
def test_at_rest_under_gravity_the_head_stays_within_one_degree_for_two_seconds(scene, tmp_path):
    result = run_impact(scene, _rest_pulse(tmp_path / "rest.csv", 2.0), timestep=DEFAULT_SETTING.timestep,
                        step_safety=DEFAULT_SETTING.safety)
    assert not result.diverged and result.columns["t"][-1] == pytest.approx(2.0)
    assert np.max(np.abs(result.columns["head_rot_deg"])) < 1.0


def test_the_start_path_hands_the_preloads_over_in_small_steps():
    baseline = np.array([0.0, 0.02, 0.2, 0.05])
    path = start_path(0.05, baseline)
    assert path[0][1] == 1.0 and np.allclose(path[0][0], 0.05)  # the co-contraction level with the preloads
    assert path[-1][1] == 0.0 and np.array_equal(path[-1][0], baseline)  # the baselines, no preload
    steps = np.diff(np.array([np.zeros(4)] + [a for a, _ in path]), axis=0)
    assert np.max(np.abs(steps)) <= START_STEP + 1e-12


def test_the_reflex_acts_on_the_stretch_of_the_row_one_delay_back(scene):
    control = MuscleControl.of(scene.model)
    mus = control.muscles
    delay, gain, threshold = 0.002, 4.0, 0.004
    control.muscles = type(mus)(mus.actuators, mus.tendons, mus.tendon_length, mus.optimal_length, mus.baseline,
                                type(mus.reflex)(delay, gain, threshold), mus.level)

    class Data:  # what MuscleControl.record reads and writes
        ten_length = scene.data.ten_length.copy()
        ctrl = np.zeros(scene.model.nu)

    rest = Data.ten_length[mus.tendons].copy()
    control.record(0.0, Data)
    assert np.array_equal(Data.ctrl[mus.actuators], np.clip(mus.baseline, 0, 1))
    Data.ten_length[mus.tendons] = rest + 0.01 * mus.optimal_length  # every muscle stretched by 0.01 L0 at 1 ms
    control.record(0.001, Data)
    assert np.array_equal(Data.ctrl[mus.actuators], mus.baseline)  # not yet: one delay back is the start
    control.record(0.002, Data)  # one delay back is t = 0 still
    assert np.array_equal(Data.ctrl[mus.actuators], mus.baseline)
    control.record(0.003, Data)  # one delay back: the stretched row at 1 ms
    assert np.allclose(Data.ctrl[mus.actuators], np.clip(mus.baseline + gain * (0.01 - threshold), 0, 1), atol=1e-12)


@pytest.mark.slow
def test_engine_and_reference_agree_with_the_muscles_and_their_reflex_and_a_missing_reflex_is_found(scene):
    """The first 10 ms of the NBDL pulse with a 2 ms stretch reflex of gain 300 (the controls change at every row):
    the engine within the bound; an engine run without the reflex is far outside it
    (over 100 times the bound). The gentle 8 ms pulse: tests/check/test_impact_reference.py."""
    pulse = data_path(NBDL_PULSE)
    scene.model.numeric(MUSCLE_CONTROL).data[:3] = [0.002, 300.0, 0.0]  # no threshold: 10 ms stretch the neck little
    engine = run_impact(scene, read_pulse(pulse), duration=0.01).columns
    description = head_neck_description(scene.model)
    assert description["muscles"]["activation"]["reflex"] == {"delay_s": 0.002, "stretch_gain": 300.0,
                                                              "threshold": 0.0}
    floors = column_floors(description["head"])
    history = reference_impact(description, pulse, duration=float(engine["t"][-1]))
    assert history.failure is None
    result = compare_impact(engine, history.columns, BOUNDS["dynamic_circle"], floors)
    assert result["pass"], result["worst"]
    plain = Scene(str(scene_path("head_neck_muscle.xml")))
    without = run_impact(plain, read_pulse(pulse), duration=0.01).columns
    wrong = compare_impact(without, history.columns, BOUNDS["dynamic_circle"], floors)
    assert not wrong["pass"] and wrong["worst"]["relative"] > 100 * BOUNDS["dynamic_circle"]


@pytest.mark.slow
def test_in_the_nbdl_pulse_the_horizon_is_a_ligament_failure_not_the_end_of_a_law(scene):
    """With every P.L.L. on its law through failure (docs/CHAIN.md §9) the 15 g run is valid until a ligament passes
    its level's failure force (measured: C7-T1's posterior arch at 88.5 ms, 405.8 against 394.0 N), later than the
    Eq 2.1 P.L.L.'s shear component left its law's rising branch (86.0 ms); no law leaves its rising branch before."""
    result = run_impact(scene, read_pulse(data_path(NBDL_PULSE)), duration=0.095)
    first = result.validity.limited_by()
    assert first.kind == "failure" and first.subject == "C7-T1.posterior_arch_ligaments"
    assert 0.086 < result.validity.valid_until == first.time and first.value > first.limit
    assert not [n for n in result.validity.notes if n.kind == "off_branch" and n.time <= first.time]
