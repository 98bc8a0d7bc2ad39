"""Scene.level_states (mjjoint/engine/level_states.py): every level's MODEL.md §11 quantities in one evaluation,
bit for bit the per-level matrix arithmetic of their definitions, written out here level by level."""

import dataclasses
import math

import mujoco
import numpy as np
import pytest

from mjjoint.engine import state as tissue
from mjjoint.engine.level_states import LevelStates
from mjjoint.engine.scene import Scene
from mjjoint.model.geometry import Circle, from_mj, osculating_circle, rot
from mjjoint.native import element_laws
from mjjoint.resources import scene_path
from mjjoint.scene import params
from mjjoint.scene.facets import FOLLOWER_JOINTS


def _radii(j):
    out = []
    for curve, x in ((j.t1_facet, j.x23), (j.c7_facet, j.x32)):
        out += [curve.r, curve.branch] if isinstance(curve, Circle) else list(osculating_circle(curve, x)[1:])
    return out


def _by_definition(scene: Scene, k: int, qc: np.ndarray, laws: np.ndarray) -> dict:
    """Level ``k``'s quantities by MODEL.md §11's matrix forms, one level at a time (the plugin's law forces)."""
    m, d, lv = scene.model, scene.data, scene.levels[k]
    j = lv.joint
    mat = d.xmat[lv.frame_body].reshape(3, 3)
    frame, origin = rot(math.atan2(mat[0, 2], mat[0, 0])), from_mj(d.xpos[lv.frame_body])

    def local(v):
        return frame.T @ (from_mj(v) - origin)

    o3, gamma = local(d.xpos[lv.body]), j.gamma + d.qpos[lv.rot_qpos]
    p12 = np.array(j.t1_facet_origin)
    if lv.follower:  # the follower's common-normal points, in either facet mode
        q = dict(zip(FOLLOWER_JOINTS, d.qpos[m.jnt_qposadr[lv.follower]], strict=True))
        x23, y23 = j.x23 + q["x23"], j.t1_facet.f(j.x23) + q["y23"]
        x32, y32 = j.x32 + q["x32"], j.c7_facet.f(j.x32) + q["y32"]
        contact = p12 + rot(j.alpha) @ np.array([x23, y23])
    else:
        c1, c2 = local(d.site_xpos[lv.t1c]), local(d.site_xpos[lv.c7c])
        r1, s1, r2, s2 = _radii(j)
        n = (c1 - c2) / (s2 * r2 - s1 * r1)
        n /= np.linalg.norm(n)
        contact = c1 + s1 * r1 * n
        x23, y23 = rot(j.alpha).T @ (contact - p12)
        x32, y32 = rot(j.alpha + gamma).T @ (c2 + s2 * r2 * n - o3)  # C7's point on the common normal
    if scene.facet == "contact" and not lv.follower:  # the circles' common normal
        normal = s1 * n
    else:
        slope = j.t1_facet.f(x23, 1)
        normal = rot(j.alpha) @ np.array([-slope, 1.0]) / math.hypot(1.0, slope)
    r = d.site_xpos[lv.site_b] - d.site_xpos[lv.site_a]
    vectors = np.column_stack([-r[:, 0], r[:, 2]]) @ frame
    slots = tissue.slots(m, d)[lv.slots]
    width = 2 if lv.component else 1
    law_f = laws[:, :width]
    if lv.component:
        forces = -lv.rows[:, params.U["u_x"]:params.U["u_y"] + 1] * law_f
    else:
        kappa = np.array([e.kappa for e in j.elements])
        forces = -(kappa * law_f[:, 0] / np.linalg.norm(vectors, axis=1))[:, None] * vectors
    return {"x23": x23, "y23": y23, "x32": x32, "y32": y32, "gamma": gamma, "o3": o3, "contact": contact,
            "F8": np.array([-qc[lv.dofs[0]], qc[lv.dofs[1]]]) @ normal,
            "deflection": slots[:, tissue.X_NOW.start:tissue.X_NOW.start + width], "vector": vectors,
            "forces": forces, "law_forces": law_f}


@pytest.mark.parametrize(("name", "facet", "element_model"), [
    ("c7t1.xml", "equality", None), ("c7t1.xml", "contact", "axial"), ("c7t1_circle.xml", "equality", "axial"),
    ("head_neck.xml", "equality", None), ("head_neck.xml", "contact", None)])
def test_every_level_s_quantities_are_their_definitions_to_the_bit(name, facet, element_model):
    scene = Scene(str(scene_path(name)), facet=facet)
    if element_model is not None:
        scene = Scene(str(scene_path(name)), facet=facet,
                      options=dataclasses.replace(scene.options, element_model=element_model))
    m, d = scene.model, scene.data
    scene.reset()
    d.qvel[:] = np.random.default_rng(3).normal(scale=2e-3, size=m.nv)
    mujoco.mj_step(m, d, 30)
    mujoco.mj_forward(m, d)
    jac = d.efc_J.reshape(d.nefc, m.nv)
    forces = scene.constraint_forces(jac, d.efc_force, scene.efc_levels())
    laws = element_laws(m, d, sum(len(lv.slots) for lv in scene.levels))
    stacked = scene.level_states(native_laws=True)
    listed = scene.states(native_laws=True)
    assert len(listed) == len(scene.levels) and stacked.bounds[-1] == sum(len(lv.slots) for lv in scene.levels)
    for k, (level, state) in enumerate(zip(scene.levels, listed, strict=True)):
        expected = _by_definition(scene, k, forces[k], laws[level.slots])
        for key, value in expected.items():
            np.testing.assert_array_equal(getattr(state, key), value, err_msg=f"{name} {facet} level {k} {key}")
    again = LevelStates.of(listed)
    for field in dataclasses.fields(LevelStates):
        np.testing.assert_array_equal(getattr(again, field.name), getattr(stacked, field.name), err_msg=field.name)


def test_python_laws_and_explicit_facet_forces_give_the_per_level_evaluation():
    """The law forces evaluated in Python (per level) and given facet forces (a quasi-static solve's) pass through
    the stacked evaluation as they are."""
    scene = Scene(str(scene_path("head_neck.xml")))
    mujoco.mj_forward(scene.model, scene.data)
    given = [np.random.default_rng(k).normal(size=scene.model.nv) for k in range(len(scene.levels))]
    s = scene.level_states(given)
    slots = tissue.slots(scene.model, scene.data)
    for k, level in enumerate(scene.levels):
        a, b = s.bounds[k], s.bounds[k + 1]
        defl = slots[level.slots][:, tissue.X_NOW]
        np.testing.assert_array_equal(s.law_forces[a:b], level.law_forces(scene.model, scene.data,
                                                                          slots[level.slots], defl))
        expected = _by_definition(scene, k, given[k], s.law_forces[a:b])
        assert s.F8[k] == expected["F8"]
