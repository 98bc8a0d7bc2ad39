"""The dynamic reference (mjjoint_reference/dynamic/dynamic.py, MODEL.md §11.1 and §17): its input, and checks of it
that do not use it: energy conservation, time reversal, the massless limit, and its failure record."""

from __future__ import annotations

import json
import math
import warnings

import numpy as np
import pytest

from mjjoint_reference import InputError, Loads, load_joint, load_loads, solve_history
from mjjoint_reference.compare import relative_deviation
from mjjoint_reference.dynamic.dynamic import VELOCITY_COLUMNS, DynamicSystem, solve_dynamic
from mjjoint_reference.dynamic.kinematics import pose_in_motion
from mjjoint_reference.joint.inertial import SLINCH_KG
from tests.helpers import DATA

#: C7's literature mass properties (mjjoint/model/inertials.py: AMMR) in the paper joint's lb-in-s units; the mass
#: centre as the circular scene places it, in the C7 frame [in].
INERTIAL = {"mass": 0.2132325 / SLINCH_KG, "inertia": 0.00022 / (SLINCH_KG * 0.0254**2), "com": [-0.6792, -0.5085]}


def _raw() -> dict:
    obj = json.loads((DATA / "c7t1_paper.json").read_text(encoding="utf-8"))
    obj["inertial"] = dict(INERTIAL)
    return obj


def _rows(loads: Loads, n: int) -> Loads:
    return Loads(loads.t[:n], loads.F13[:n], loads.F23[:n], loads.M3[:n])


RAMP = load_loads(DATA / "loads_ramp.csv")


def _ramp_and_hold(ramp_rows: int, hold: float, dt: float) -> Loads:
    """The ramp's first ``ramp_rows`` rows, then held for ``hold`` s in rows ``dt`` apart."""
    held = np.arange(1, round(hold / dt) + 1) * dt + RAMP.t[ramp_rows - 1]
    cols = [np.concatenate([c[:ramp_rows], np.full(len(held), c[ramp_rows - 1])])
            for c in (RAMP.F13, RAMP.F23, RAMP.M3)]
    return Loads(np.concatenate([RAMP.t[:ramp_rows], held]), *cols)


# -- the inertial object --------------------------------------------------------------------------

def test_joint_without_inertial_is_massless_and_refused_by_the_dynamic_solver():
    obj = _raw()
    del obj["inertial"]
    joint = load_joint(obj)
    assert joint.inertial is None
    with pytest.raises(InputError, match="'inertial'"):
        solve_dynamic(joint, _rows(RAMP, 2))


def test_inertial_is_read_in_the_files_units():
    inertial = load_joint(_raw()).inertial
    assert inertial.mass == pytest.approx(0.2132325 / 175.1268, rel=1e-6)
    assert inertial.com == (-0.6792, -0.5085)


@pytest.mark.parametrize(("edit", "field"), [
    ({"mass": -1e-3}, "inertial.mass"),
    ({"mass": 0.2132325}, "inertial.mass"),  # kg in a lb-in-s file: a 37 kg vertebra
    ({"inertia": 0.0}, "inertial.inertia"),
    ({"inertia": 10.0}, "inertial.inertia"),  # radius of gyration 90 in
    ({"com": [-679.2, -508.5]}, "inertial.com"),  # thousandths of an inch
    ({"com": [1.0]}, "inertial.com"),
    ({"mass": "heavy"}, "inertial.mass"),
])
def test_bad_inertial_names_the_field_and_range(tmp_path, edit, field):
    obj = _raw()
    obj["inertial"].update(edit)
    path = tmp_path / "joint.json"
    path.write_text(json.dumps(obj), encoding="utf-8")
    with pytest.raises(InputError) as info:
        load_joint(path)
    assert info.value.field == field
    assert str(path) in str(info.value)


def test_missing_inertial_key_is_an_error():
    obj = _raw()
    del obj["inertial"]["inertia"]
    with pytest.raises(InputError, match=r"inertial\.inertia"):
        load_joint(obj)


def test_mass_centre_given_inertially_is_converted_like_the_points():
    """``c7_points_frame = inertial_initial``: the mass centre turns with the C7 points into C7's frame."""
    obj = _raw()
    joint = load_joint(obj)
    turn = joint.alpha + joint.gamma_0
    c, s = math.cos(turn), math.sin(turn)
    from mjjoint_reference.joint.model import SolverModel

    o3 = SolverModel(joint, RAMP.row(0)).geometry(joint.x23_0, joint.x32_0, joint.gamma_0).O3
    to_inertial = lambda p: (o3 + np.array([[c, -s], [s, c]]) @ np.asarray(p)).tolist()  # noqa: E731
    obj["c7_points_frame"] = "inertial_initial"
    obj["c7_load_point"] = to_inertial(obj["c7_load_point"])
    for e in obj["elements"]:
        e["c7_point"] = to_inertial(e["c7_point"])
    obj["inertial"]["com"] = to_inertial(INERTIAL["com"])
    assert load_joint(obj).inertial.com == pytest.approx(INERTIAL["com"], abs=1e-12)


# -- checks of the physics ------------------------------------------------------------------------

def _energy(joint, cols) -> np.ndarray:
    """Kinetic + elastic potential − potential of the (held) loads, from the result table alone."""
    i = joint.inertial
    kinetic = 0.5 * i.mass * (cols["G_x_dot"] ** 2 + cols["G_y_dot"] ** 2) + 0.5 * i.inertia * cols["gamma_dot"] ** 2
    elastic = 0.0
    for e in joint.elements:
        x = cols[f"del{e.id}"]
        a1, a2, a3, a4, _ = e.constants
        elastic = elastic + a1 * x + a2 * x**2 / 2 + a3 * x**3 / 3 + a4 * x**4 / 4
    turn = joint.alpha + cols["gamma"]
    px, py = joint.c7_load_point
    r22 = np.stack([cols["O3_x"] + np.cos(turn) * px - np.sin(turn) * py,
                    cols["O3_y"] + np.sin(turn) * px + np.cos(turn) * py])
    loads = -(cols["F13"] * r22[0] + cols["F23"] * r22[1] + cols["M3"] * cols["gamma"])
    return kinetic + elastic + loads, kinetic


@pytest.mark.slow
def test_energy_is_conserved_while_the_loads_hold():
    """Axial model, no velocity term, no slack: a conservative system. After a 10 ms ramp the loads hold and C7
    rings; kinetic + elastic − load potential stays constant to the integrator's tolerance."""
    joint = load_joint(_raw()).with_options(element_model="axial", velocity_enabled=False, slack=False)
    loads = _ramp_and_hold(6, 0.01, 0.0005)
    history = solve_dynamic(joint, loads)
    assert history.ok
    energy, kinetic = _energy(joint, history.columns)
    hold = loads.t >= loads.t[5]
    assert kinetic[hold].max() > 1e-7  # it rings (in·lb): energy moves between kinetic and elastic
    drift = np.ptp(energy[hold]) / np.ptp(kinetic[hold])
    assert drift < 1e-7  # measured 7e-9 at rtol 1e-10
    ramp = ~hold
    assert np.ptp(energy[ramp]) > 100 * np.ptp(energy[hold])  # the loads' work is visible while they change


@pytest.mark.slow
def test_time_reversal_returns_to_the_start():
    """Conservative joint: run 10 ms, reverse the velocities and the load history: C7 comes back to rest at the
    static state of row 0."""
    joint = load_joint(_raw()).with_options(element_model="component", velocity_enabled=False)
    loads = _rows(RAMP, 6)
    forward = solve_dynamic(joint, loads)
    c = forward.columns
    back = Loads(loads.t[-1] - loads.t[::-1], loads.F13[::-1], loads.F23[::-1], loads.M3[::-1])
    start = [c["x23"][-1], c["x32"][-1], -c["x23_dot"][-1], -c["x32_dot"][-1]]
    backward = solve_dynamic(joint, back, start=start, model=forward.model)  # the same reference vectors
    b = backward.columns
    for name in ("x23", "x32", "gamma", "F8", "f3_x", "f7_y"):
        assert relative_deviation(b[name][::-1], c[name])[1] < 1e-6, name
    assert abs(b["x23_dot"][-1]) < 1e-6 * np.abs(c["x23_dot"]).max()


@pytest.mark.slow
def test_massless_limit_closes_on_the_quasi_static_reference_at_rate_one_half():
    """Without a velocity term, the jump in the load rate at t = 0 makes C7 ring about the quasi-static path with
    an amplitude ∝ sqrt(m): each quartering of mass and inertia halves the deviation (rate 1/2 in the mass)."""
    joint = load_joint(_raw()).with_options(velocity_enabled=False)
    loads = _rows(RAMP, 6)
    static = solve_history(joint, loads).columns
    devs = []
    for scale in (1.0, 1 / 4, 1 / 16):
        cols = solve_dynamic(joint, loads, inertial=joint.inertial.scaled(scale), rtol=1e-8).columns
        devs.append(max(relative_deviation(cols[q], static[q])[1] for q in ("gamma", "x23", "x32", "F8", "f3_mag")))
    ratios = np.array(devs[:-1]) / np.array(devs[1:])
    print(devs, ratios)
    assert np.all((ratios > 1.7) & (ratios < 2.4)), (devs, ratios)


@pytest.mark.slow
def test_tolerance_controls_the_error():
    """Tightening rtol by 100 moves the history by less than 1e-6 of range: the answer is the integrator's."""
    joint = load_joint(_raw())
    loads = _rows(RAMP, 6)
    loose, tight = (solve_dynamic(joint, loads, rtol=r).columns for r in (1e-8, 1e-10))
    for name in ("gamma", "x23", "F8", "f4_x"):
        assert relative_deviation(loose[name], tight[name])[1] < 1e-6


def test_result_table_has_the_quasi_static_columns_and_the_velocities(tmp_path):
    joint = load_joint(_raw())
    loads = _rows(RAMP, 3)
    dynamic = solve_dynamic(joint, loads)
    static = solve_history(joint, loads)
    assert set(static.columns) <= set(dynamic.columns)
    assert set(VELOCITY_COLUMNS) <= set(dynamic.columns)
    assert dynamic.columns["x23_dot"][0] == 0.0 and dynamic.columns["x23_dot"][-1] != 0.0
    # row 0 is the static state: the same as the quasi-static reference's
    for name in ("x23", "F8", "f3_x", "M2"):
        assert dynamic.columns[name][0] == pytest.approx(static.columns[name][0], rel=1e-9, abs=1e-12)
    log = dynamic.convergence_log()
    assert log[1]["steps"] > 0 and log[1]["nfev"] > log[1]["steps"] and log[1]["rtol"] == 1e-10
    path = tmp_path / "r.csv"
    dynamic.write_csv(path)
    assert "dynamic reference" in path.read_text(encoding="utf-8").splitlines()[0]


@pytest.mark.slow
def test_anti_damping_form_diverges_with_the_hazard_reported_and_rows_kept():
    """The paper's x·ẋ form with mass: the damping matrix is indefinite and the motion grows; the run stops at
    the time it diverges, says why, and keeps the rows before it."""
    joint = load_joint(_raw()).with_options(velocity_form="x_xdot")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        history = solve_dynamic(joint, _rows(RAMP, 5))
    assert history.failure is not None
    assert "anti-damping" in history.failure.reason
    assert 0 < history.failure.step < 5
    assert len(history.steps) == history.failure.step
    assert history.failure.t > history.loads.t[history.failure.step - 1]
    assert any("damping matrix indefinite" in w for w in history.warnings)
    assert any("growing mode" in w for w in history.warnings)
    assert history.steps[0].hazard.growth_rate > 100.0


@pytest.mark.slow
def test_dissipative_form_is_stable():
    history = solve_dynamic(load_joint(_raw()), _rows(RAMP, 4))
    assert history.ok
    assert all(st.hazard.damping_min_eig >= 0.0 and st.hazard.stable for st in history.steps)


def test_small_angle_joint_is_refused():
    with pytest.raises(InputError, match="trig"):
        solve_dynamic(load_joint(_raw()).with_options(trig="small_angle"), _rows(RAMP, 2))


# -- the engine's facet follower as a part of the model (MODEL.md §17.2) ----------------------------------------

@pytest.mark.slow
def test_a_follower_without_inertia_is_the_plain_reference():
    from mjjoint_reference.dynamic.dynamic import FollowerInertia

    joint, loads = load_joint(_raw()), _rows(RAMP, 4)
    plain = solve_dynamic(joint, loads).columns
    zero = solve_dynamic(joint, loads, follower=FollowerInertia(0.0, 0.0, 0.0, 0.0)).columns
    for name in ("F8", "gamma", "x23", "f3_x"):
        assert np.abs(zero[name] - plain[name]).max() <= 1e-11 * np.abs(plain[name]).max(), name


@pytest.mark.slow
def test_a_welded_follower_moves_as_a_heavier_c7_and_F8_is_the_weld_force():
    """Two formulations: Lagrange's equations with the follower's mass and inertia welded to C7 (the follower path),
    and Newton–Euler of a C7 that carries them itself. The motion is the same; the follower's F8 (the force the
    follower exerts on C7) is the heavier C7's F8 less the follower's own normal inertial force, m_f a_G · n."""
    from mjjoint_reference.dynamic.dynamic import FollowerInertia

    raw = _raw()
    joint, loads = load_joint(raw), _rows(RAMP, 4)
    m, inertia = joint.inertial.mass, joint.inertial.inertia
    follower = FollowerInertia(0.05 * m, 0.05 * inertia, 0.0, 0.0)
    with_follower = solve_dynamic(joint, loads, follower=follower)
    raw["inertial"] = {**raw["inertial"], "mass": 1.05 * m, "inertia": 1.05 * inertia}
    heavy = solve_dynamic(load_joint(raw), loads, model=with_follower.model)
    a, b = with_follower.columns, heavy.columns
    for name in ("gamma", "x23", "x32", "f3_x"):
        assert np.abs(a[name] - b[name]).max() <= 1e-9 * np.ptp(b[name]), name
    assert np.abs(a["F8"] - b["F8"]).max() > 1e-4 * np.ptp(b["F8"])  # the follower's inertia is not in the weld force
    system = DynamicSystem(with_follower.model, joint.inertial, follower)
    for k, t in enumerate(loads.t):
        y = np.array([a["x23"][k], a["x32"][k], a["x23_dot"][k], a["x32_dot"][k]])
        inst = system.instant(float(t), y, loads.row(k))
        _, bias, _ = pose_in_motion(system.model, y[:2], y[2:], system.points)
        accel = inst.pose.J[system.i_com] @ inst.qdd + bias[system.i_com]
        assert a["F8"][k] == pytest.approx(b["F8"][k] - 0.05 * m * accel @ inst.pose.normal,
                                           abs=1e-8 * np.ptp(b["F8"]))
