"""The facets' active set in time (mjjoint/engine/facet_switch.py, docs/MODEL.md §17.3): closed by its equality
until that pulls, open on its gap limit until the gap closes."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from mjjoint.engine.facet_switch import FacetSwitch
from mjjoint.engine.scene import Scene
from tests.helpers import CIRCLE, DEFAULT


def _stepped(scene: Scene, switch: FacetSwitch, loads: np.ndarray, steps: int) -> list[tuple[bool, float, float]]:
    """Semi-implicit Euler steps under constant ``loads`` (F13, F23, M3); per step (closed, compression, gap)."""
    m, d = scene.model, scene.data
    out = []
    for _ in range(steps):
        mujoco.mj_step1(m, d)
        d.qfrc_applied[:] = scene.load_force(loads)
        mujoco.mj_step2(m, d)
        mujoco.mj_forward(m, d)
        before = switch.closed[0]
        force, gap = switch.compression()[0], scene.levels[0].facet_gap(d)
        switch.update()
        out.append((bool(before), float(force), gap))
    return out


@pytest.mark.parametrize("path", [CIRCLE, DEFAULT])
def test_the_facet_opens_where_its_equality_pulls_and_closes_where_the_gap_closes(path):
    scene = Scene(path, facet="contact")
    scene.reset()
    scene.model.opt.integrator = mujoco.mjtIntegrator.mjINT_EULER
    scene.model.opt.timestep = 1e-5
    switch = FacetSwitch(scene)
    switch.close_all()
    f13, f23, m3 = scene.loads0
    pressed = _stepped(scene, switch, np.array([f13, f23, m3]), 200)
    assert all(closed and force > 0.0 for closed, force, _ in pressed)  # the section 5.1 loads press it
    assert switch.closed[0] and switch.switches == 0
    pulled = _stepped(scene, switch, np.array([f13, -20.0 * f23, m3]), 400)  # C7 pulled off T1
    k = next(i for i, (closed, _, _) in enumerate(pulled) if not closed)  # the first step it is open
    assert pulled[k - 1][1] < 0.0 and all(force > 0.0 for _, force, _ in pulled[:k - 1])  # it opened as it pulled
    assert not switch.closed[0] and pulled[-1][2] > 1e-7 and np.isnan(pulled[-1][1])  # apart: no equality row
    pushed = _stepped(scene, switch, np.array([f13, 20.0 * f23, m3]), 2000)  # and pushed back
    j = next(i for i, (closed, _, _) in enumerate(pushed) if closed)
    assert pushed[j - 1][2] <= 0.0 < min(gap for _, _, gap in pushed[:j - 1])  # closed as the gap closed
    assert switch.closed[0] and switch.switches == 2


def test_a_closing_is_an_inelastic_impact_onto_the_contact():
    """At the closing switch the velocities are projected onto the closed contact: the gap's rate 0 (the
    reference's inelastic impulse, docs/MODEL.md §17.3), the follower's weld kept; the overlap is that one step."""
    scene = Scene(DEFAULT, facet="contact")
    scene.reset()
    m, d = scene.model, scene.data
    m.opt.integrator, m.opt.timestep = mujoco.mjtIntegrator.mjINT_EULER, 1e-5
    switch = FacetSwitch(scene)
    switch.close_all()
    f13, f23, m3 = scene.loads0
    _stepped(scene, switch, np.array([f13, -20.0 * f23, m3]), 400)
    assert not switch.closed[0]
    level = scene.levels[0]
    for _ in range(2000):  # pushed back, until the switch closes it
        mujoco.mj_step1(m, d)
        d.qfrc_applied[:] = scene.load_force(np.array([f13, 20.0 * f23, m3]))
        mujoco.mj_step2(m, d)
        mujoco.mj_forward(m, d)
        gap, rate = level.facet_gap(d), -level.gap_side * d.ten_velocity[level.gap]
        if switch.update():
            break
    assert switch.closed[0] and gap <= 0.0 and rate < -1e-4  # m/s: it met the facet, closing
    mujoco.mj_forward(m, d)
    assert gap == level.facet_gap(d) and -gap <= -rate * m.opt.timestep  # m: the positions are the step's
    assert abs(-level.gap_side * d.ten_velocity[level.gap]) < 1e-12 * abs(rate)  # no closing rate left
    weld = np.flatnonzero(d.efc_id[:d.nefc] == m.equality("facet_weld").id)
    assert np.abs(d.efc_vel[weld]).max() < 1e-11 * abs(rate)  # the follower stays welded (1.3e-12 measured)
    switch.restore()
    assert scene.model.tendon_limited[scene.levels[0].gap] == 1


def test_the_switch_needs_contact_mode():
    with pytest.raises(ValueError, match="contact"):
        FacetSwitch(Scene(CIRCLE))
