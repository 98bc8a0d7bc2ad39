"""The reference's pulse reader and the head-neck chain's dynamic reference (mjjoint_reference/formats/pulse.py,
head.py, head_neck.py; docs/CHAIN.md §8.1): reading, hand-checkable statics and kinematics."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from mjjoint_reference.chain.chain_model import ChainModel
from mjjoint_reference.errors import InputError
from mjjoint_reference.formats.pulse import STANDARD_GRAVITY, Pulse, read_pulse
from mjjoint_reference.head_neck.base_motion import BaseMotion
from mjjoint_reference.head_neck.head import GRAVITY, parse_head
from mjjoint_reference.head_neck.head_neck import (
    HELD,
    HeadNeckDynamics,
    load_head_neck,
    parse_head_neck,
    solve_head_neck,
)

ROOT = Path(__file__).resolve().parents[2]
DESCRIPTION = ROOT / "assets" / "head_neck.json"
UNITS = "# units: t=ms ax=g az=g theta=deg\n"


def _pulse_file(tmp_path, text: str) -> Path:
    path = tmp_path / "pulse.csv"
    path.write_text(text)
    return path


@pytest.mark.parametrize(("text", "field"), [
    ("t,ax,az,theta\n0,0,0,0\n1,0,0,0\n2,0,0,0\n3,0,0,0\n", "units"),
    ("# units: t=min ax=g az=g theta=deg\nt,ax,az,theta\n0,0,0,0\n1,0,0,0\n2,0,0,0\n3,0,0,0\n", "units"),
    ("# units: t=ms ax=g az=g\nt,ax,az,theta\n0,0,0,0\n1,0,0,0\n2,0,0,0\n3,0,0,0\n", "units"),
    (UNITS + "t,ax,theta\n0,0,0\n1,0,0\n2,0,0\n3,0,0\n", "header"),
    (UNITS + "t,ax,az,theta\n0,0,0,0\n1,0,0,0\n2,0,0,0\n", "rows"),
    (UNITS + "t,ax,az,theta\n0,0,0,0\n1,x,0,0\n2,0,0,0\n3,0,0,0\n", "ax (line 4)"),
    (UNITS + "t,ax,az,theta\n0,0,0,0\n1,0,nan,0\n2,0,0,0\n3,0,0,0\n", "az (line 4)"),
    (UNITS + "t,ax,az,theta\n1,0,0,0\n2,0,0,0\n3,0,0,0\n4,0,0,0\n", "t (line 3)"),
    (UNITS + "t,ax,az,theta\n0,0,0,0\n2,0,0,0\n2,0,0,0\n3,0,0,0\n", "t (line 5)"),
])
def test_a_bad_pulse_names_the_file_and_the_field(tmp_path, text, field):
    path = _pulse_file(tmp_path, text)
    with pytest.raises(InputError) as err:
        read_pulse(path)
    assert err.value.field == field and str(path) in str(err.value)


def test_the_prescribed_motion_integrates_the_linear_accelerations_exactly(tmp_path):
    """ax = −t [g, t in ms] ramps linearly (x2, posterior, = s t³/6), az is constant (y2 = −a t²/2: crash z is
    inferior), theta a parabola (the not-a-knot spline reproduces it: its second derivative is constant)."""
    t = np.arange(6) * 2.0  # ms
    rows = "\n".join(f"{ti:g},{-ti:g},3,{0.5 * 400.0 * (ti * 1e-3) ** 2 * 180 / math.pi:.15g}" for ti in t)
    motion = BaseMotion(read_pulse(_pulse_file(tmp_path, f"{UNITS}t,ax,az,theta\n{rows}\n")))
    s = STANDARD_GRAVITY / 1e-3  # the x2 acceleration's slope [m/s^3]
    for ti in (0.0013, 0.0047, 0.0081):
        assert motion.position(ti)[0] == pytest.approx(s * ti ** 3 / 6, rel=1e-12)
        assert motion.position(ti)[1] == pytest.approx(-3 * STANDARD_GRAVITY * ti ** 2 / 2, rel=1e-12)
        assert motion.velocity(ti)[0] == pytest.approx(s * ti ** 2 / 2, rel=1e-12)
        assert motion.angle(ti, 2) == pytest.approx(400.0, rel=1e-9)
        assert motion.angle(ti) == pytest.approx(200.0 * ti ** 2, rel=1e-9)


def test_a_bad_head_names_its_field():
    desc = json.loads(DESCRIPTION.read_text())
    with pytest.raises(InputError) as err:
        parse_head({**desc["head"], "mass_kg": 45.0})
    assert err.value.field == "head.mass_kg"
    neck = {**desc["head"]["upper_neck"], "flexion_deg_at_Nm": [[2.0, 10.0], [1.0, 20.0]]}
    with pytest.raises(InputError) as err:
        parse_head({**desc["head"], "upper_neck": neck})
    assert err.value.field == "head.upper_neck.flexion_deg_at_Nm"
    with pytest.raises(InputError) as err:
        parse_head_neck({k: v for k, v in desc.items() if k != "head"})
    assert err.value.field == "head"
    with pytest.raises(InputError) as err:  # no mass properties anywhere for C7
        solve_head_neck(parse_head_neck(desc), Pulse(np.arange(4) * 1e-3, *np.zeros((3, 4))))
    assert err.value.field == "vertebrae[1].mass_kg"


def test_the_bilinear_hinge_passes_through_its_points():
    neck = parse_head(json.loads(DESCRIPTION.read_text())["head"]).upper_neck.laws[0]
    for (m, a), sign, table in ((neck.flexion[0], 1, neck.flexion), (neck.extension[1], -1, neck.extension)):
        assert neck.curve(sign * a) == pytest.approx(-sign * m, rel=1e-12)
        assert table[0, 1] < table[1, 1]
    assert neck.curve(0.0) == 0.0


def _masses(desc: dict) -> dict:
    """Every moving vertebra with the same small mass properties (a hand-made chain: no literature table)."""
    vertebrae = [desc["vertebrae"][0]] + [{"name": v["name"], "mass_kg": 0.2, "inertia_kg_m2": [2e-4, 4e-4, 2e-4],
                                           "com_m": [0.0, 0.01]} for v in desc["vertebrae"][1:]]
    return {**desc, "vertebrae": vertebrae}


@pytest.fixture(scope="module")
def head_neck():
    return load_head_neck(_masses(json.loads(DESCRIPTION.read_text())))


@pytest.mark.slow
def test_at_rest_the_head_hangs_on_its_hinge_and_t1_carries_every_weight(head_neck):
    """The static start by hand: the hinge force on the head is its weight, the hinge moment its weight's lever
    arm, and the bottom level carries the weight of every body above it (nothing accelerates)."""
    model = ChainModel(head_neck.chain, head_neck.loads0())
    dynamics = HeadNeckDynamics(head_neck, model)
    y, residual, _ = dynamics.static_start()
    inst = dynamics.instant(y, HELD)
    assert np.max(np.abs(np.concatenate([inst.qdd, inst.psidd]))) < 1e-7
    weight = dynamics.head_mass * GRAVITY / head_neck.length  # the chain's units
    np.testing.assert_allclose(inst.H, [0.0, weight], rtol=0, atol=1e-9 * weight)
    arm = inst.head_G - inst.hinge
    assert inst.moment == pytest.approx(arm[0] * weight, rel=1e-8)
    history = solve_head_neck(head_neck, Pulse(np.arange(4) * 1e-3, *np.zeros((3, 4))), rtol=1e-8)
    c, chain = history.columns, history.chain_columns
    total = (float(np.sum(dynamics.chain.mass)) + dynamics.head_mass) * GRAVITY / head_neck.length
    np.testing.assert_allclose(chain["L1.F22"], total, rtol=1e-9)
    np.testing.assert_allclose(chain["L1.F12"], 0.0, atol=1e-9 * total)
    assert np.max(np.abs(c["head_rot_deg"])) < 1e-8
    np.testing.assert_allclose(np.hypot(c["Fx"], c["Fz"]), head_neck.head.mass * GRAVITY, rtol=1e-9)
    assert history.failure is None and residual < 1e-7


@pytest.mark.slow
def test_the_head_acceleration_is_the_second_derivative_of_its_position(head_neck):
    """Kinematics of the moving frame: the head's world acceleration (from T1's acceleration, the Euler,
    centripetal and Coriolis terms and the relative one) against central differences of its world position."""
    t = np.arange(11) * 2e-4
    pulse = Pulse(t, np.full(t.size, -8 * STANDARD_GRAVITY), np.full(t.size, 2 * STANDARD_GRAVITY),
                  0.5 * 3000.0 * t ** 2)
    c = solve_head_neck(head_neck, pulse, rtol=1e-9).columns
    h = t[1] - t[0]
    for axis, name in (("x", "head_ax"), ("z", "head_az")):  # Numerov: Δ²x / h² = (a₋ + 10 a + a₊) / 12 + O(h⁴)
        position, a = c[f"T1_{axis}"] + c[f"head_{axis}_rel_T1"], c[name]
        fd = (position[2:] - 2 * position[1:-1] + position[:-2]) / h ** 2
        numerov = (a[:-2] + 10 * a[1:-1] + a[2:]) / 12
        assert np.max(np.abs(fd[1:] - numerov[1:])) < 1e-3 * np.max(np.abs(a))  # row 0: before the pulse acts
    rate, omega = np.radians(c["head_rot_deg"]), c["head_omega"]
    fd = (rate[2:] - rate[:-2]) / (2 * h)
    simpson = (omega[:-2] + 4 * omega[1:-1] + omega[2:]) / 6  # the central difference is the mean rate over 2h
    assert np.max(np.abs(fd[1:] - simpson[1:])) < 1e-3 * np.max(np.abs(omega))


@pytest.mark.slow
def test_a_shorter_run_is_the_start_of_the_whole_one(head_neck):
    """``duration`` stops at a row but keeps T1's angle the spline through every row (a spline through fewer rows
    would differ near its end), so the shorter run repeats the first rows of the whole one."""
    t = np.arange(4) * 2e-3
    pulse = Pulse(t, -STANDARD_GRAVITY * np.array([0, 2, 4, 4]), np.zeros(4), np.radians([0, 0.1, 0.4, 0.9]))
    whole = solve_head_neck(head_neck, pulse, rtol=1e-8).columns
    short = solve_head_neck(head_neck, pulse, duration=0.004, rtol=1e-8).columns
    assert len(short["t"]) == 3
    for name, values in short.items():
        np.testing.assert_array_equal(values, whole[name][:3])


@pytest.mark.slow
def test_every_impact_column_has_a_value_per_recorded_row(head_neck):
    """The element forces, rotations and facet forces come from the chain's table, the rest from the recorder: one
    row each per recorded time (an element-force slice [:rows] there was a no-op and is gone)."""
    t = np.arange(4) * 2e-3
    pulse = Pulse(t, -STANDARD_GRAVITY * np.array([0, 2, 4, 4]), np.zeros(4), np.zeros(4))
    history = solve_head_neck(head_neck, pulse, duration=0.002, rtol=1e-8)
    lengths = {k: len(v) for k, v in history.columns.items()}
    assert set(lengths.values()) == {2} and {"L1.rot_deg", "L1.F8"} <= set(lengths)
    assert len(history.chain_columns["t"]) == 2


@pytest.mark.slow
def test_with_c1_a_body_at_rest_each_hinge_carries_the_weights_above_it():
    """The two-joint upper neck by hand: at rest the C0-C1 force is the head's weight, C1-C2's the head's and C1's,
    each hinge's moment the lever arm of the weights above it, and the bottom level carries every weight."""
    desc = _masses(json.loads(DESCRIPTION.read_text()))
    desc["head"] = {k: v for k, v in json.loads((ROOT / "mjjoint" / "data" / "neck" / "head_two_joints.json")
                                                .read_text()).items() if k != "schema"}
    for joint in ("C0C1", "C1C2"):  # stiff enough for one rest state near upright on this hand-made chain
        for key in ("flexion_deg_at_Nm", "extension_deg_at_Nm"):
            desc["head"]["upper_neck"][joint][key] = [[5 * m, a] for m, a in desc["head"]["upper_neck"][joint][key]]
    hn = load_head_neck(desc)
    dynamics = HeadNeckDynamics(hn, ChainModel(hn.chain, hn.loads0()))
    assert dynamics.k == 2
    y, residual, _ = dynamics.static_start()
    inst = dynamics.instant(y, HELD)
    assert np.max(np.abs(np.concatenate([inst.qdd, inst.psidd]))) < 1e-7 and residual < 1e-7
    head_w, c1_w = (m * GRAVITY / hn.length for m in dynamics.masses[::-1])
    np.testing.assert_allclose(inst.H, [0.0, head_w], rtol=0, atol=1e-9 * head_w)  # C0-C1 on the head
    assert inst.moment == pytest.approx((inst.head_G - inst.hinge)[0] * head_w, rel=1e-8)
    history = solve_head_neck(hn, Pulse(np.arange(4) * 1e-3, *np.zeros((3, 4))), rtol=1e-8)
    c, chain = history.columns, history.chain_columns
    total = float(np.sum(dynamics.chain.mass)) * GRAVITY / hn.length + head_w + c1_w
    np.testing.assert_allclose(chain["L1.F22"], total, rtol=1e-9)
    np.testing.assert_allclose(np.hypot(c["Fx"], c["Fz"]), hn.head.mass * GRAVITY, rtol=1e-9)
    assert np.max(np.abs(c["head_rot_deg"])) < 1e-8 and history.failure is None
    assert {"c0c1_rot_deg", "c1c2_rot_deg", "c0c1_moment", "c1c2_moment"} <= set(c)
