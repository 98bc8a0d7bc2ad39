"""The plugin's contract with the user's model: mjData.userdata is the user's, the plugin's own numbers (the
numerics' ids, the quasi-static slots) live in its plugin state."""

import mujoco
import numpy as np

from mjjoint.engine import state as tissue
from mjjoint.engine.quasistatic import solve_history
from mjjoint.engine.scene import Scene
from mjjoint.layout import LAYOUT
from mjjoint.model.loads import read_loads
from mjjoint.resources import scene_path

USER_DATA = np.array([3.0, -1.5, 2.5e7, 0.125, -42.0])


def _with_userdata(name: str) -> mujoco.MjModel:
    spec = mujoco.MjSpec.from_file(str(scene_path(name)))
    spec.nuserdata = len(USER_DATA)
    return spec.compile()


def test_the_users_userdata_survives_dynamic_steps_and_a_quasi_static_history():
    model = _with_userdata("c7t1_circle.xml")
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    data.userdata[:] = USER_DATA
    data.qvel[:] = 0.01
    for _ in range(50):
        mujoco.mj_step(model, data)
    np.testing.assert_array_equal(data.userdata, USER_DATA)
    assert np.abs(tissue.slots(model, data)[:5, tissue.X_NOW]).max() > 0  # the deflections are in the state

    scene = Scene(model)
    result = solve_history(scene, read_loads(None)[0][:4])  # leaves the plugin in quasi-static mode
    assert bool(np.all(result.columns["converged"]))
    qs = tissue.quasistatic(scene.model, scene.data)
    assert qs[tissue.MODE] == 1.0 and qs[tissue.DT] > 0
    scene.data.userdata[:] = USER_DATA
    scene.data.qpos[scene.model.joint("C7_rot").qposadr[0]] += 1e-4
    mujoco.mj_forward(scene.model, scene.data)  # quasi-static rates from the slots
    np.testing.assert_array_equal(scene.data.userdata, USER_DATA)


def test_the_plugin_resolves_the_ids_into_its_state_once_and_again_if_they_are_lost():
    model = mujoco.MjModel.from_xml_path(str(scene_path("c7t1_circle.xml")))
    data = mujoco.MjData(model)
    state = tissue.tissue_state(model, data)
    resolved = LAYOUT["TISSUE_STATE"].index("resolved")
    options = LAYOUT["TISSUE_STATE"].index("id_options")
    assert state[resolved] == 1.0
    assert state[options] == model.numeric("mjjoint_options").id
    data.qpos[model.joint("C7_rot").qposadr[0]] = 0.01
    mujoco.mj_forward(model, data)
    forces = data.qfrc_passive.copy()
    state[:] = 0.0  # a state from outside that holds no ids
    mujoco.mj_forward(model, data)
    assert state[resolved] == 1.0 and state[options] == model.numeric("mjjoint_options").id
    np.testing.assert_array_equal(data.qfrc_passive, forces)
