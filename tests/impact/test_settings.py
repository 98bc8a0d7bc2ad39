"""Impact run settings (mjjoint/impact/run.py): today's results kept bit for bit, the stated-accuracy defaults."""

import dataclasses
import importlib.util
import itertools
import json
from pathlib import Path

import numpy as np
import pytest

from mjjoint.check.impact import column_floors, head_neck_description
from mjjoint.cli.app import main
from mjjoint.engine.scene import Scene
from mjjoint.errors import ExitCode, InputError
from mjjoint.impact.pulse import read_pulse
from mjjoint.impact.report import NBDL_PULSE
from mjjoint.impact.run import DEFAULT_SETTING, PRECISE_SETTING, SETTINGS, run_impact, setting_for
from mjjoint.resources import data_path, scene_path
from tests.recorded_versions import on_recorded_versions

#: The first 100 ms of the NBDL impact of assets/head_neck.xml at RK4 1e-5 s, every column, computed with
#: ``run_impact(scene, pulse, duration=0.1)``; ``_meta``: steps, start residual, base tracking, start omega^2. Made at
#: main's fa06589, made again when the tissue plugin's component model came to map its forces through one wrench
#: per body (mjjoint/engine/native/tissue.c, a change of rounding only: against the first recording every column
#: within 1.2e-7 of its range, the facet forces F8; the head rotation 2e-15, Fz 8.6e-11, as another release), and
#: again when the run came to record the rigid facets' accelerations and forces at each row instead of MuJoCo's soft
#: constraint's (mjjoint/engine/exact_facets.py, MODEL.md §17.4): the trajectory and every column of the state bit
#: for bit, the acceleration-level columns (:data:`ACCELERATION_LEVEL`) by up to 8.4e-6 of their range (L3.F8).
#: Made again when the shipped pulse's az became SAE-downward, the negative of the source's superior-positive T1 z
#: (mjjoint/data/neck/nbdl_15g/README.md; a change of the input: the head rotation moves by 0.90 deg within 100 ms);
#: the run before, driven by the pulse with az negated back, is the stored one bit for bit (checked at the change).
MAIN = Path(__file__).parent / "data" / "impact_rk4_1e-5_main.npz"
#: The same run as first recorded, at fa06589 (per-element Jacobians in the plugin), kept to hold today's code to it:
#: driven, as then, by the pulse with the az of that time (:func:`_pulse_as_first_recorded`).
FIRST = Path(__file__).parent / "data" / "impact_rk4_1e-5_fa06589.npz"
BENCHMARK = Path(__file__).parents[2] / "benchmarks" / "impact_precision.py"

ACCELERATION_LEVEL = ("head_alpha", "head_ax", "head_az", "Fx", "Fz", "My", "T1_ax_local", "OC_ax_local")
"""The columns at the acceleration level (with every level's ``F8``): the rigid facets' since the stored run was
last made; the first recording has MuJoCo's soft constraint's there."""

SOFT_FORCE_TOL = 1e-5
"""The first recording's acceleration-level columns (MuJoCo's soft facet constraint) against today's (the rigid
facets' at the same states), per column, relative to its range: the soft constraint's own error at the sampled
states, measured 8.4e-6 (L3.F8; head α 5.7e-6, Fz 5.1e-6) over these 100 ms (MODEL.md §17.4)."""

OTHER_RELEASE_TOL = 1e-6
"""The stored run against another MuJoCo or numpy release, per column, relative to its range: another release's
constraint solver and rounding, amplified by 10,000 RK4 steps of a stiff neck (MuJoCo 4.0.1 with numpy 1.24:
1.2e-7, the facet forces L2.F8; positions far less); 1000x below the default's stated accuracy (1e-3)."""


@pytest.mark.slow
@pytest.mark.versions
def test_today_s_settings_give_main_s_results_bit_for_bit():
    """Bit for bit on the versions the stored run was made with (tests/recorded_versions.py); on others every
    column within :data:`OTHER_RELEASE_TOL` of its range and the same steps."""
    stored = np.load(MAIN)
    result = run_impact(Scene(str(scene_path("head_neck.xml"))), read_pulse(data_path(NBDL_PULSE)), duration=0.1)
    assert list(result.columns) == [k for k in stored.files if k != "_meta"]
    exact = on_recorded_versions()
    for name, values in result.columns.items():
        if exact:
            np.testing.assert_array_equal(values, stored[name], err_msg=name)
        else:
            span = float(np.ptp(stored[name]))
            np.testing.assert_allclose(values, stored[name], rtol=0, atol=OTHER_RELEASE_TOL * span, err_msg=name)
    steps, residual, tracking, omega2 = stored["_meta"]
    assert result.steps == steps
    if exact:
        assert (result.start_residual, result.base_tracking, result.start_omega2) == (residual, tracking, omega2)


@pytest.mark.slow
def test_today_s_code_gives_the_first_recorded_results_within_a_change_of_rounding():
    """Against the run as first recorded (before the plugin's per-body wrenches and the rigid facets' outputs; the
    pulse's az of that time), every column of the state within :data:`OTHER_RELEASE_TOL` of its range: a change of
    the arithmetic's order, not of the results (measured 1.2e-7), on any version; the acceleration-level columns
    within :data:`SOFT_FORCE_TOL`, the soft constraint's error the rigid facets' outputs leave out (measured 8.4e-6),
    and beyond rounding (the first recording's are MuJoCo's soft forces)."""
    first = np.load(FIRST)
    result = run_impact(Scene(str(scene_path("head_neck.xml"))), _pulse_as_first_recorded(), duration=0.1)
    assert list(result.columns) == [k for k in first.files if k != "_meta"]
    soft = []
    for name, values in result.columns.items():
        span = float(np.ptp(first[name]))
        acceleration = name in ACCELERATION_LEVEL or name.endswith(".F8")
        tol = SOFT_FORCE_TOL if acceleration else OTHER_RELEASE_TOL
        np.testing.assert_allclose(values, first[name], rtol=0, atol=tol * span, err_msg=name)
        if name.endswith(".F8"):
            soft.append(float(np.max(np.abs(values - first[name]))) / span)
    assert min(soft) > 5 * OTHER_RELEASE_TOL  # the facet forces are not the soft ones
    assert result.steps == first["_meta"][0]


def _pulse_as_first_recorded():
    """The shipped pulse as it was when :data:`FIRST` was recorded: its az the source's superior-positive T1 z,
    the negative of today's SAE-downward one (the same numbers, negated exactly)."""
    pulse = read_pulse(data_path(NBDL_PULSE))
    return dataclasses.replace(pulse, az=-pulse.az)


def test_the_accuracy_picks_the_fastest_measured_setting_within_it_and_refuses_what_none_meets():
    assert setting_for(1e-3) is DEFAULT_SETTING and setting_for(1.0) is SETTINGS[0]
    assert setting_for(PRECISE_SETTING.accuracy) is PRECISE_SETTING
    assert (PRECISE_SETTING.integrator, PRECISE_SETTING.timestep) == ("RK4", 1e-5)  # today's settings
    assert all(a.accuracy >= b.accuracy for a, b in itertools.pairwise(SETTINGS))  # fastest (least accurate) first
    assert all(s.measured <= s.accuracy for s in SETTINGS)  # each states no more than was measured
    for bad in (PRECISE_SETTING.accuracy / 10, float("nan"), -1.0):
        with pytest.raises(InputError) as err:
            setting_for(bad)
        assert err.value.field == "--accuracy" and PRECISE_SETTING.name in err.value.allowed


@pytest.mark.parametrize(("options", "expected"), [
    ([], DEFAULT_SETTING), (["--precise"], PRECISE_SETTING), (["--accuracy", "1e-3"], DEFAULT_SETTING),
    (["--accuracy", str(PRECISE_SETTING.accuracy)], PRECISE_SETTING)])
def test_impact_runs_at_the_setting_asked_for_and_the_summary_states_its_accuracy(options, expected, capsys):
    code = main(["impact", str(scene_path("head_neck.xml")), "--duration", "0.002", "--json", *options])
    info = json.loads(capsys.readouterr().out)
    assert code == ExitCode.OK
    settings = info["settings"]
    assert (settings["integrator"], settings["timestep_s"], settings["step_safety"]) == (
        expected.integrator, expected.timestep, expected.safety)
    assert settings["accuracy"]["setting"] == expected.name
    assert settings["accuracy"]["stated_accuracy"] == expected.accuracy
    assert settings["accuracy"]["measured_deviation"] == expected.measured


def test_an_explicit_time_step_is_today_s_rk4_and_not_claimed_measured_and_mixing_is_refused(capsys):
    code = main(["impact", str(scene_path("head_neck.xml")), "--duration", "0.002", "--json", "--timestep", "2e-5"])
    settings = json.loads(capsys.readouterr().out)["settings"]
    assert code == ExitCode.OK and (settings["integrator"], settings["timestep_s"]) == ("RK4", 2e-5)
    assert settings["step_safety"] is None and settings["accuracy"]["setting"] == "RK4 2e-05 s"
    assert settings["accuracy"]["stated_accuracy"] is None
    code = main(["impact", str(scene_path("head_neck.xml")), "--precise", "--integrator", "Euler"])
    assert code == ExitCode.INPUT and "--timestep/--integrator" in capsys.readouterr().err


@pytest.mark.slow
def test_the_default_setting_is_within_its_stated_accuracy_of_the_cached_reference():
    """The whole 299 ms NBDL impact at the default setting against the dynamic reference cached by
    benchmarks/impact_precision.py (the benchmark refuses a cache whose scene or pulse changed; so does this test)."""
    bench = _benchmark()
    scene = Scene(str(scene_path("head_neck.xml")))
    reference = bench.read_reference(scene, data_path(NBDL_PULSE))
    floors = column_floors(head_neck_description(scene.model)["head"])
    result = run_impact(scene, read_pulse(data_path(NBDL_PULSE)), timestep=DEFAULT_SETTING.timestep,
                        integrator=DEFAULT_SETTING.integrator, step_safety=DEFAULT_SETTING.safety)
    assert not result.diverged and result.columns["t"].size == reference["t"].size
    worst, column = bench.worst(result.columns, reference, floors)
    assert worst <= DEFAULT_SETTING.accuracy, column
    assert worst == pytest.approx(DEFAULT_SETTING.measured, rel=1e-2)  # the deviation the setting states (3 digits)


def _benchmark():
    spec = importlib.util.spec_from_file_location("impact_precision", BENCHMARK)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_collision_is_skipped_where_no_two_geoms_can_collide_and_given_back_after_the_run():
    """The head-neck scene's bones are drawn, not collided: an impact run skips MuJoCo's collision stage (its results
    are today's to the bit: test_today_s_settings_give_main_s_results_bit_for_bit); a scene where two geoms could
    collide keeps it; the caller's flags come back after the run."""
    import mujoco

    from mjjoint.impact.run import idle_stages

    scene = Scene(str(scene_path("head_neck.xml")))
    m = scene.model
    assert idle_stages(m) == mujoco.mjtDisableBit.mjDSBL_CONTACT
    flags = m.opt.disableflags
    result = run_impact(scene, read_pulse(data_path(NBDL_PULSE)), duration=0.001)
    assert result.steps > 0 and m.opt.disableflags == flags
    m.geom_contype[:2] = m.geom_conaffinity[:2] = 1
    assert idle_stages(m) == 0
