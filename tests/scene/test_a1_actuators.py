"""The constant-A1 actuators of chain scenes: built only where the element model uses them.

The axial model without slack splits Eq 2.1 between native tendon springs, a zero-gain actuator whose bias is
−κ A1, and the plugin's velocity term (mjjoint.scene.configure); every other model leaves the actuators at zero,
yet MuJoCo evaluates each one at every step. Chain scenes therefore build them only for that model, and a scene
without them runs the axial model on the plugin alone (the whole law): both must give the same forces.
"""

from __future__ import annotations

import json

import mujoco
import numpy as np
import pytest

from mjjoint.engine.scene import Scene
from mjjoint.resources import scene_path
from mjjoint.scene.chain import build_chain_spec, parse_chain, top_loads
from mjjoint.scene.configure import Options
from mjjoint.scene.params import element_tendons, numeric

TOP = (0.0, -53.4, 0.9)  # a load at C2 [N, N, N m]


def _model(**physics) -> mujoco.MjModel:
    obj = json.loads(scene_path("c2t1.json").read_text())
    for level in obj["levels"]:
        level.update(physics)
    chain = parse_chain(obj)
    return build_chain_spec(chain, top_loads(len(chain.levels), TOP)).compile()


def _tissue_force(scene: Scene, qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
    m, d = scene.model, scene.data
    d.qpos[:], d.qvel[:] = qpos, qvel
    mujoco.mj_forward(m, d)
    return d.qfrc_passive + d.qfrc_actuator


def test_actuators_only_for_the_native_split():
    component = _model()
    axial = _model(element_model="axial", slack=False)
    assert component.nu == 0
    assert axial.nu == len(element_tendons(axial))


@pytest.mark.slow
def test_axial_model_without_actuators_runs_on_the_plugin_with_the_same_forces():
    with_a1 = Scene(_model(element_model="axial", slack=False))
    without = Scene(_model(), options=Options("axial", slack=False))
    assert numeric(with_a1.model, "mjjoint_options")[5] == 1.0  # native springs and actuators carry A1..A4
    assert numeric(without.model, "mjjoint_options")[5] == 0.0  # the plugin carries the whole law
    rng = np.random.default_rng(3)
    qpos = with_a1.data.qpos + 2e-4 * rng.standard_normal(with_a1.model.nq)
    qvel = 1e-2 * rng.standard_normal(with_a1.model.nv)
    native = _tissue_force(with_a1, qpos, qvel)
    plugin = _tissue_force(without, qpos, qvel)
    assert np.max(np.abs(native)) > 1.0  # the perturbed state loads the elements
    np.testing.assert_allclose(plugin, native, rtol=0, atol=1e-9 * np.max(np.abs(native)))
