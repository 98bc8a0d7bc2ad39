"""The reference's muscle (written from MuJoCo's documentation) against MuJoCo's own muscle actuator.

A slider moves one end of a straight spatial tendon, so the actuator length is the slider's position plus a fixed
offset and its velocity is the slider's rate. MuJoCo's actuator force and activation rate at each (length,
velocity, activation, control) are compared with the reference's, computed without MuJoCo, over the whole operating
range and beyond it on both sides (activations outside [0, 1] included), for the default curve shape and a changed
one with a smoothed time constant.
"""

from __future__ import annotations

import itertools

import mujoco
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from mjjoint_reference import InputError
from mjjoint_reference.law.muscle import (
    Muscle,
    MuscleBank,
    MuscleShape,
    active_force_length,
    active_force_velocity,
    passive_force_length,
    quintic_sigmoid,
)

OFFSET_M = 0.05  # the tendon's fixed end lies this far from the slider's zero

SCENE = """
<mujoco>
  <compiler autolimits="true"/>
  <worldbody>
    <site name="fixed" pos="{offset} 0 0"/>
    <body name="slider">
      <joint name="x" type="slide" axis="1 0 0"/>
      <geom type="sphere" size="0.01" mass="1"/>
      <site name="moving"/>
    </body>
  </worldbody>
  <tendon><spatial name="path"><site site="fixed"/><site site="moving"/></spatial></tendon>
  <actuator>
    <muscle name="m" tendon="path" force="{force}" lengthrange="{lr0} {lr1}" range="{r0} {r1}"
            lmin="{lmin}" lmax="{lmax}" vmax="{vmax}" fpmax="{fpmax}" fvmax="{fvmax}"
            timeconst="{tau_act} {tau_deact}" tausmooth="{tausmooth}"/>
  </actuator>
</mujoco>
"""

DEFAULT = Muscle(name="m", peak_force_N=250.0, length_range_m=(0.08, 0.12))
CHANGED = Muscle(name="m", peak_force_N=80.0, length_range_m=(0.03, 0.05), operating_range=(0.6, 1.3),
                 shape=MuscleShape(lmin=0.4, lmax=1.8, vmax=8.0, fpmax=0.9, fvmax=1.6),
                 time_constants_s=(0.02, 0.07), tau_smooth=0.3)


def _mujoco_muscle(muscle: Muscle) -> tuple[mujoco.MjModel, mujoco.MjData]:
    shape = muscle.shape
    xml = SCENE.format(offset=OFFSET_M, force=muscle.peak_force_N, lr0=muscle.length_range_m[0],
                       lr1=muscle.length_range_m[1], r0=muscle.operating_range[0], r1=muscle.operating_range[1],
                       lmin=shape.lmin, lmax=shape.lmax, vmax=shape.vmax, fpmax=shape.fpmax, fvmax=shape.fvmax,
                       tau_act=muscle.time_constants_s[0], tau_deact=muscle.time_constants_s[1],
                       tausmooth=muscle.tau_smooth)
    model = mujoco.MjModel.from_xml_string(xml)
    return model, mujoco.MjData(model)


def _mujoco_at(model, data, length: float, velocity: float, activation: float, control: float):
    """MuJoCo's actuator force and activation rate with the tendon at ``length`` moving at ``velocity``."""
    # the tendon runs from the fixed site at +OFFSET to the slider at q: length = OFFSET - q for q < OFFSET
    data.qpos[0] = OFFSET_M - length
    data.qvel[0] = -velocity
    data.act[0] = activation
    data.ctrl[0] = control
    mujoco.mj_forward(model, data)
    assert data.actuator_length[0] == pytest.approx(length, rel=1e-12)
    return data.actuator_force[0], data.act_dot[0]


@pytest.mark.slow
@pytest.mark.parametrize("muscle", [DEFAULT, CHANGED], ids=["default", "changed"])
def test_force_and_activation_rate_match_mujoco_over_the_operating_range_and_beyond(muscle):
    model, data = _mujoco_muscle(muscle)
    low, high = muscle.length_range_m
    span = high - low
    # lengths from well below the active curve's lmin to beyond lmax, velocities past ±vmax
    lengths = np.linspace(low - 1.0 * span, high + 1.5 * span, 41)
    vmax_m_s = muscle.shape.vmax * muscle.optimal_length_m
    velocities = np.linspace(-1.3 * vmax_m_s, 1.3 * vmax_m_s, 15)
    activations = (-0.1, 0.0, 0.05, 0.4, 1.0, 1.2)
    controls = (0.0, 0.3, 1.0, 1.7)
    compared = 0
    for length, velocity, activation, control in itertools.product(lengths, velocities, activations, controls):
        if length <= 0.0:
            continue
        force, rate = _mujoco_at(model, data, length, velocity, activation, control)
        expected_force = muscle.force(length, velocity, activation)
        expected_rate = muscle.activation_rate(control, activation)
        assert expected_force == pytest.approx(force, rel=1e-12, abs=1e-12 * muscle.peak_force_N)
        assert expected_rate == pytest.approx(rate, rel=1e-12, abs=1e-12)
        compared += 1
    assert compared > 9_000  # every combination with a positive length


def test_the_comparison_can_fail_a_muscle_with_another_curve():
    """The same scene with one shape constant changed disagrees: the comparison is not vacuous."""
    model, data = _mujoco_muscle(DEFAULT)
    other = Muscle(name="m", peak_force_N=250.0, length_range_m=(0.08, 0.12), shape=MuscleShape(fvmax=1.25))
    force, _ = _mujoco_at(model, data, 0.11, 0.05, 1.0, 1.0)
    assert other.force(0.11, 0.05, 1.0) != pytest.approx(force, rel=1e-6)


def test_optimal_and_tendon_lengths_map_the_length_range_onto_the_operating_range():
    muscle = CHANGED
    for end in (0, 1):
        assert muscle.scaled_length(muscle.length_range_m[end]) == pytest.approx(muscle.operating_range[end])
    assert muscle.optimal_length_m == pytest.approx(0.02 / 0.7)


def test_curves_have_their_documented_landmarks():
    shape = MuscleShape()
    assert active_force_length(1.0, shape) == 1.0
    assert active_force_length(shape.lmin, shape) == 0.0
    assert active_force_length(shape.lmax, shape) == 0.0
    assert passive_force_length(1.0, shape) == 0.0
    b = 0.5 * (1.0 + shape.lmax)
    assert passive_force_length(b, shape) == pytest.approx(0.5 * shape.fpmax)
    assert passive_force_length(0.5 * (b + shape.lmax), shape) == pytest.approx(shape.fpmax)
    assert active_force_velocity(0.0, shape) == 1.0
    assert active_force_velocity(-shape.vmax, shape) == 0.0
    assert active_force_velocity(10 * shape.vmax, shape) == shape.fvmax
    assert quintic_sigmoid(0.5) == 0.5


@given(st.floats(0.0, 2.5), st.floats(-2.0, 2.0))
def test_curves_are_continuous(length, velocity):
    shape = MuscleShape()
    step = 1e-9
    for curve, x in ((active_force_length, length), (passive_force_length, length),
                     (active_force_velocity, velocity)):
        assert abs(curve(x + step, shape) - curve(x, shape)) < 1e-6


@pytest.mark.parametrize(("change", "field"), [
    ({"peak_force_N": 0.0}, "muscles[trap].peak_force_N"),
    ({"peak_force_N": float("nan")}, "muscles[trap].peak_force_N"),
    ({"length_range_m": (0.1, 0.05)}, "muscles[trap].length_range_m"),
    ({"length_range_m": (-0.1, 0.05)}, "muscles[trap].length_range_m"),
    ({"operating_range": (0.0, 1.0)}, "muscles[trap].operating_range"),
    ({"time_constants_s": (0.01, -0.04)}, "muscles[trap].time_constants_s"),
    ({"tau_smooth": -0.1}, "muscles[trap].tau_smooth"),
])
def test_bad_muscle_input_names_the_muscle_and_the_field(change, field):
    arguments = {"name": "trap", "peak_force_N": 100.0, "length_range_m": (0.1, 0.2)} | change
    with pytest.raises(InputError) as raised:
        Muscle(**arguments)
    assert raised.value.field == field


@pytest.mark.parametrize(("change", "field"), [({"lmin": 1.2}, "lmin"), ({"lmax": 0.9}, "lmax"),
                                                ({"vmax": 0.0}, "vmax"), ({"fpmax": -1.0}, "fpmax"),
                                                ({"fvmax": 1.0}, "fvmax")])
def test_bad_shape_names_the_constant(change, field):
    with pytest.raises(InputError) as raised:
        MuscleShape(**change)
    assert raised.value.field == field


def test_a_bank_gives_each_muscles_own_numbers_exactly():
    """MuscleBank (the dynamic reference's every-muscle evaluation) against Muscle.force and .activation_rate one by
    one, over muscles of two shapes and two sets of time constants, bit for bit."""
    other = MuscleShape(lmin=0.44, lmax=1.81, vmax=10.0, fpmax=0.8, fvmax=1.4)
    muscles = [Muscle(name=f"m{k}", peak_force_N=50.0 + 10 * k, length_range_m=(0.05 + 0.01 * k, 0.09 + 0.01 * k),
                      shape=other if k % 2 else MuscleShape(), time_constants_s=(0.01, 0.04) if k < 3 else (0.02, 0.05),
                      tau_smooth=0.0 if k < 4 else 0.2)
               for k in range(6)]
    bank = MuscleBank(muscles)
    rng = np.random.default_rng(7)
    for _ in range(20):
        lengths = rng.uniform(0.03, 0.2, 6)
        speeds, act, ctrl = rng.uniform(-1.0, 1.0, 6), rng.uniform(0.0, 1.0, 6), rng.uniform(-0.2, 1.2, 6)
        one = [float(m.force(x, v, a)) for m, x, v, a in zip(muscles, lengths, speeds, act, strict=True)]
        rate = [float(m.activation_rate(u, a)) for m, u, a in zip(muscles, ctrl, act, strict=True)]
        assert bank.forces(lengths, speeds, act).tolist() == one
        assert bank.activation_rates(ctrl, act).tolist() == rate
