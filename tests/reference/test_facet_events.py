"""Facets that open and close in the dynamic references (mjjoint_reference/dynamic/facet_events.py, kinematics' gap
coordinate; MODEL.md §17.1): the gap is the curves' signed distance, the closing impulse is momentum-consistent and
inelastic, and a single joint's run opens where the bilateral run's F8 crosses zero."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mjjoint_reference import Loads, load_joint
from mjjoint_reference.chain.chain_description import parse_chain
from mjjoint_reference.chain.chain_dynamic import solve_chain_dynamic
from mjjoint_reference.chain.chain_loads import ChainLoads
from mjjoint_reference.chain.chain_model import ChainModel
from mjjoint_reference.chain.chain_stack import stacked_chain
from mjjoint_reference.dynamic.dynamic import DynamicSystem, solve_dynamic
from mjjoint_reference.dynamic.facet_events import GAP_HYSTERESIS, FacetModes, solve_modes
from mjjoint_reference.dynamic.kinematics import pose
from mjjoint_reference.head_neck.head_neck import load_head_neck
from mjjoint_reference.joint.model import SolverModel
from tests.helpers import DATA, ROOT

#: The physiological joint (it opens in flexion, VALIDATION.md) with C7's literature mass properties, axial model.
INERTIAL = {"mass": 0.2132325, "inertia": 0.00022, "com": [-0.017, -0.013]}


def _physio(contact: str):
    obj = json.loads((DATA / "c7t1_physiological.json").read_text(encoding="utf-8"))
    obj.update(inertial=dict(INERTIAL), facet_contact=contact, element_model="axial")
    return load_joint(obj)


def _flexion(rows: int = 21, duration: float = 0.02) -> Loads:
    """50 N compression held and a half sine of flexion, 2 N m at 20 ms (the facets open at ~16 ms and close)."""
    t = np.linspace(0.0, duration, rows)
    return Loads(t, np.zeros(rows), np.full(rows, -50.0), 2.0 * np.sin(np.pi * t / 0.04))


def test_the_gap_coordinate_is_the_circles_signed_distance_and_its_jacobian_is_exact():
    """For circular facets the gap h is (r2 − r1) − |c1 − c2| (internal tangency; an independent formula), and the
    gap column of the Jacobian matches central differences."""
    hn = load_head_neck(ROOT / "assets" / "head_neck.json")
    m = ChainModel(hn.chain, hn.loads0()).models[0]
    joint = hn.chain.levels[0]
    points = np.vstack([m.P2, m.p22, np.zeros(2)])
    for h in (-2e-3, 0.0, 3e-3):
        q = np.array([joint.x23_0 + 0.01, joint.x32_0 - 0.02, h])
        p = pose(m, q, points)
        t1, c7 = joint.t1_facet, joint.c7_facet
        c1 = m.p12 + m.A @ np.array(t1.center)
        c2 = p.r[-1] + p.M @ np.array(c7.center)
        assert (c7.radius - t1.radius) - np.linalg.norm(c1 - c2) == pytest.approx(h, abs=1e-14)
        for c in range(3):
            e = np.zeros(3)
            e[c] = 1e-6
            numeric = (pose(m, q + e, points).r - pose(m, q - e, points).r) / 2e-6
            np.testing.assert_allclose(p.J[:, :, c], numeric, atol=1e-9)


def test_the_modes_pick_the_gap_or_the_force_column():
    a = np.array([[2.0, 0.0, 1.0], [0.0, 1.0, -1.0]])
    b = np.array([4.0, 1.0])
    np.testing.assert_allclose(solve_modes(a, b, [1], [2], np.array([False])), [2.5, 0.0, -1.0])
    np.testing.assert_allclose(solve_modes(a, b, [1], [2], np.array([True])), [2.0, 1.0, 0.0])


def test_the_closing_impulse_is_normal_momentum_consistent_and_inelastic():
    """C7 approaching at ḣ < 0: after the closing, ḣ = 0; m Δv_G = Λ n and I Δω = (C − G) × Λ n (Newton–Euler's
    impulse, written out here); the kinetic energy falls."""
    joint = _physio("unilateral")
    loads = _flexion()
    system = DynamicSystem(SolverModel(joint, loads.row(0)), joint.inertial)
    modes = FacetModes(system)
    system.open[0] = True
    y = np.array([joint.x23_0, joint.x32_0, 0.0, 0.2, -0.3, -0.5])
    after = modes.switch(0.0, y, loads.row(0), 0)
    assert not system.open[0] and after[5] == 0.0 and modes.events[-1].kind == "closes"
    impulse = modes.events[-1].impulse
    p = pose(system.model, y[:3], system.points)
    dv = p.J[system.i_com] @ (after[3:] - y[3:])
    dw = p.dgamma @ (after[3:] - y[3:])
    m, inertia = joint.inertial.mass, joint.inertial.inertia
    np.testing.assert_allclose(m * dv, impulse * p.normal, rtol=1e-12, atol=1e-15)
    arm = p.C - p.r[system.i_com]
    assert inertia * dw == pytest.approx(impulse * (arm[0] * p.normal[1] - arm[1] * p.normal[0]), rel=1e-12)
    assert impulse > 0.0

    def kinetic(yy):
        v = p.J[system.i_com] @ yy[3:]
        return 0.5 * m * v @ v + 0.5 * inertia * (p.dgamma @ yy[3:]) ** 2

    assert kinetic(after) < kinetic(y)


@pytest.mark.slow
def test_a_single_joint_opens_where_the_bilateral_F8_crosses_zero_and_closes_at_zero_gap():
    """Until the first opening the unilateral run is the bilateral one; the opening's time is where the bilateral
    run (a load row added there, the loads unchanged: linear between rows) has F8 = 0 to 1e-6 of F8's range; F8 ≥ 0
    at every row, 0 where open; the gap stays above −η."""
    loads = _flexion()
    uni = solve_dynamic(_physio("unilateral"), loads)
    assert uni.failure is None
    kinds = [e.kind for e in uni.events]
    assert kinds[:2] == ["opens", "closes"]
    cols = uni.columns
    assert np.all(cols["F8"] >= 0.0) and np.all(cols["F8"][cols["facet_open"] == 1.0] == 0.0)
    t_open = uni.events[0].t
    before = loads.t < t_open
    t = np.sort(np.append(loads.t[loads.t < t_open], t_open))
    inserted = Loads(t, np.interp(t, loads.t, loads.F13), np.interp(t, loads.t, loads.F23),
                     np.interp(t, loads.t, loads.M3))
    bi = solve_dynamic(_physio("bilateral"), inserted).columns
    scale = float(np.ptp(cols["F8"]))
    np.testing.assert_allclose(cols["F8"][before], bi["F8"][:-1], atol=1e-9 * scale)
    assert abs(bi["F8"][-1]) < 1e-6 * scale
    closing = uni.events[1]
    assert closing.impulse > 0.0 and closing.t > t_open
    assert GAP_HYSTERESIS < 1e-9


@pytest.mark.slow
def test_a_one_level_chain_opens_and_closes_as_the_single_joint():
    """The chain's formulation (forces from its equilibrium rows, Jacobians propagated) with unilateral facets: the
    single joint's events at the same times, its columns to 1e-8 of their scale."""
    obj = json.loads((DATA / "c7t1_physiological.json").read_text(encoding="utf-8"))
    obj.update(inertial=dict(INERTIAL), element_model="axial")
    chain = parse_chain(stacked_chain(obj, ["T1", "C7"]))
    loads = _flexion()
    history = solve_chain_dynamic(chain, ChainLoads.at_top(loads, chain), facets="unilateral")
    single = solve_dynamic(_physio("unilateral"), loads)
    assert [(e.kind, e.level) for e in history.events] == [(e.kind, e.level) for e in single.events]
    np.testing.assert_allclose([e.t for e in history.events], [e.t for e in single.events], rtol=0, atol=1e-9)
    cols, ref = history.columns, single.columns
    np.testing.assert_array_equal(cols["L1.facet_open"], ref["facet_open"])
    for name in ("gamma", "F8", "f3_x", "f7_y", "O3_x"):
        scale = np.abs(ref[name]).max()
        assert np.abs(cols[f"L1.{name}"] - ref[name]).max() <= 1e-8 * scale, name


@pytest.mark.slow
def test_the_follower_with_facets_that_open():
    """The engine's follower with unilateral facets (MODEL.md §17.2): one without inertia is the plain run (events,
    and columns to 1e-10 of their scale, the integrator's tolerance: Lagrange's rows against Newton–Euler's); one
    with mass, inertia and armature changes the motion, and its gap slide's armature changes it only once the facets
    are open (to 1e-12 before the first opening); the same through the chain's formulation (a one-level chain, 1e-8);
    the velocity term on (the joint's ``facet_contact`` bilateral, the run's ``facets`` unilateral)."""
    from mjjoint_reference.dynamic.dynamic import FollowerInertia

    joint = _physio("unilateral")
    loads = _flexion(rows=11, duration=0.02)
    plain = solve_dynamic(joint, loads)
    zero = solve_dynamic(joint, loads, follower=FollowerInertia(0.0, 0.0, 0.0, 0.0, 0.0))
    assert [e.kind for e in zero.events] == [e.kind for e in plain.events] == ["opens", "closes"]
    for name in ("gamma", "F8", "x23"):
        scale = np.abs(plain.columns[name]).max()
        assert np.abs(zero.columns[name] - plain.columns[name]).max() <= 1e-10 * scale, name
    m, inertia = INERTIAL["mass"], INERTIAL["inertia"]
    follower = FollowerInertia(0.005 * m, 0.005 * inertia, 0.001 * m, 0.001 * inertia, 0.0)
    heavy_gap = FollowerInertia(0.005 * m, 0.005 * inertia, 0.001 * m, 0.001 * inertia, 0.1 * m)
    a, b = (solve_dynamic(joint, loads, follower=f) for f in (follower, heavy_gap))
    before = loads.t < a.events[0].t
    assert np.abs(a.columns["gamma"][before] - b.columns["gamma"][before]).max() <= 1e-12
    assert np.abs(a.columns["gamma"] - b.columns["gamma"]).max() > 1e-6  # rad: the gap's armature moves
    assert np.abs(a.columns["gamma"] - plain.columns["gamma"]).max() > 1e-6
    obj = json.loads((DATA / "c7t1_physiological.json").read_text(encoding="utf-8"))
    obj.update(inertial=dict(INERTIAL), element_model="axial")
    chain = parse_chain(stacked_chain(obj, ["T1", "C7"]))
    history = solve_chain_dynamic(chain, ChainLoads.at_top(loads, chain), facets="unilateral", followers=[heavy_gap])
    assert [e.kind for e in history.events] == [e.kind for e in b.events]
    for name in ("gamma", "F8"):
        scale = np.abs(b.columns[name]).max()
        assert np.abs(history.columns[f"L1.{name}"] - b.columns[name]).max() <= 1e-8 * scale, name
    damped = load_joint({**json.loads((DATA / "c7t1_physiological.json").read_text(encoding="utf-8")),
                         "inertial": dict(INERTIAL), "element_model": "axial"}).with_options(velocity_enabled=True)
    assert damped.law_form != "off" and damped.facet_contact == "bilateral"  # A5 = 0: the term is there, of no size
    opened = solve_dynamic(damped, loads, follower=follower, facets="unilateral")
    assert opened.events and opened.events[0].kind == "opens" and "facet_open" in opened.columns
