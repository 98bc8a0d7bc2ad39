"""The engine plugin ``mjjoint.tissue``: the shipped scenes carry it, MuJoCo alone runs their tissue forces with it,
a host without it refuses them, and it runs on ``mujoco.rollout``'s threads."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import mujoco
import mujoco.rollout
import numpy as np
import pytest

from benchmarks.passive_baseline import PassiveForces, without_plugin
from mjjoint.engine.scene import Scene
from mjjoint.native import PLUGIN, has_plugin, library_path
from mjjoint.resources import scene_path
from mjjoint.scene.assets import SHIPPED_SCENES
from mjjoint.scene.params import SceneError

ROOT = Path(__file__).resolve().parents[2]
SCENES = [*SHIPPED_SCENES, "c2t1.xml"]


def perturbed(model: mujoco.MjModel, seed: int) -> mujoco.MjData:
    """A state off home: every joint moved and moving (a few hundredths of a mm or mrad, a few cm/s or rad/s)."""
    rng = np.random.default_rng(seed)
    d = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, d, model.key("home").id)
    d.qpos[:] += rng.uniform(-2e-5, 2e-5, model.nq)
    d.qvel[:] = rng.uniform(-0.05, 0.05, model.nv)
    return d


@pytest.mark.parametrize("name", SCENES)
def test_the_plain_model_has_the_tissue_forces_of_the_callback(name):
    """``MjModel.from_xml_path`` of a shipped scene: ``qfrc_passive`` is the global callback's on the same scene
    without its plugin instance (DESIGN.md's former path), to 1e-12 of the largest force, after a perturbation."""
    path = scene_path(name)
    model = mujoco.MjModel.from_xml_path(str(path))
    assert has_plugin(model)
    bare = without_plugin(path)
    assert not has_plugin(bare)
    for seed in range(3):
        d_plugin, d_bare = perturbed(model, seed), perturbed(bare, seed)
        mujoco.mj_forward(model, d_plugin)
        mujoco.mj_forward(bare, d_bare)
        inert = d_bare.qfrc_passive.copy()
        with PassiveForces():
            mujoco.mj_forward(bare, d_bare)
        scale = np.abs(d_plugin.qfrc_passive).max()
        assert scale > 1.0  # the tissue acts
        np.testing.assert_array_equal(inert, 0.0)  # without either the tissue is inert (no native springs here)
        assert np.abs(d_plugin.qfrc_passive - d_bare.qfrc_passive).max() <= 1e-12 * scale
        np.testing.assert_array_equal(d_plugin.qfrc_applied, 0.0)


def _python(code: str) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, env=env,
                          timeout=60)


@pytest.mark.slow
def test_a_host_without_the_plugin_refuses_the_scene_and_import_mjjoint_registers_it():
    scene = str(scene_path("c7t1.xml"))
    bare = _python(f"import mujoco\nmujoco.MjModel.from_xml_path({scene!r})")
    assert bare.returncode != 0
    assert f"XML Error: plugin {PLUGIN} not found" in bare.stderr  # MuJoCo's own message, naming the plugin
    with_mjjoint = _python(f"import mjjoint, mujoco\nprint(mujoco.MjModel.from_xml_path({scene!r}).nplugin)")
    assert with_mjjoint.returncode == 0, with_mjjoint.stderr
    assert with_mjjoint.stdout.strip() == "1"


@pytest.mark.slow
def test_a_plugin_directory_serves_the_scene_as_simulate_loads_it(tmp_path):
    """``simulate`` calls ``mj_loadAllPluginLibraries`` on its ``mujoco_plugin`` directory: a copy of the library
    there is all a host needs (no mjjoint import)."""
    plugin_dir = tmp_path / "mujoco_plugin"
    plugin_dir.mkdir()
    shutil.copy(library_path(), plugin_dir)
    scene = str(scene_path("c7t1.xml"))
    run = _python(f"import mujoco\nmujoco.mj_loadAllPluginLibraries({str(plugin_dir)!r})\n"
                  f"m = mujoco.MjModel.from_xml_path({scene!r}); d = mujoco.MjData(m)\n"
                  f"d.qpos[m.joint('C7_rot').qposadr[0]] = 0.01; mujoco.mj_forward(m, d)\n"
                  f"print(abs(d.qfrc_passive).max() > 1.0)")
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "True"


def test_scene_refuses_a_model_without_the_plugin(tmp_path):
    text = scene_path("c7t1_circle.xml").read_text(encoding="utf-8")
    start, end = text.index("<extension>"), text.index("</extension>") + len("</extension>")
    old = tmp_path / "old.xml"
    old.write_text(text[:start] + text[end:], encoding="utf-8")
    with pytest.raises(SceneError, match=f"old.xml: declares no {PLUGIN} engine plugin"):
        Scene(old)


def test_a_model_without_mjjoint_parameters_fails_to_compile():
    xml = (f'<mujoco><extension><plugin plugin="{PLUGIN}"><instance name="t"/></plugin></extension>'
           "<worldbody><body><joint/><geom size='.1'/></body></worldbody></mujoco>")
    with pytest.raises(ValueError, match="not an mjjoint scene: no custom numeric 'mjjoint_options'"):
        mujoco.MjModel.from_xml_string(xml)


def test_a_second_instance_adds_nothing():
    text = scene_path("c7t1_circle.xml").read_text(encoding="utf-8")
    twice = text.replace('<instance name="tissue" />', '<instance name="tissue" /><instance name="again" />')
    one, two = mujoco.MjModel.from_xml_string(text), mujoco.MjModel.from_xml_string(twice)
    assert two.nplugin == 2
    d1, d2 = perturbed(one, 0), perturbed(two, 0)
    mujoco.mj_forward(one, d1)
    mujoco.mj_forward(two, d2)
    np.testing.assert_array_equal(d1.qfrc_passive, d2.qfrc_passive)


def test_rollout_on_several_threads_equals_single_steps():
    """``mujoco.rollout`` with 4 threads, 8 initial states of ``c7t1.xml`` (plugin forces, no global callback):
    bit-identical to ``mj_step`` one state at a time."""
    model = mujoco.MjModel.from_xml_path(str(scene_path("c7t1.xml")))
    model.opt.timestep = 1e-5
    nstate, nstep = 8, 200
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    initial = np.empty((nstate, mujoco.mj_stateSize(model, spec)))
    for k in range(nstate):
        d = perturbed(model, k)
        mujoco.mj_getState(model, d, initial[k], spec)
    assert mujoco.get_mjcb_passive() is None
    datas = [mujoco.MjData(model) for _ in range(4)]
    states, _ = mujoco.rollout.rollout(model, datas, initial, nstep=nstep)
    for k in (0, nstate - 1):
        d = mujoco.MjData(model)
        mujoco.mj_setState(model, d, initial[k], spec)
        for _ in range(nstep):
            mujoco.mj_step(model, d)
        final = np.empty(initial.shape[1])
        mujoco.mj_getState(model, d, final, spec)
        np.testing.assert_array_equal(states[k, -1], final)
    moved = np.abs(states[:, -1, 1:] - initial[:, 1:]).max()
    assert moved > 1e-6  # the tissue moved C7 (a ringing, not a state at rest)


def test_element_laws_refuses_a_buffer_of_another_size():
    """The C function writes 2 values per element tendon (tendon_user[0] > 0) unchecked: a buffer sized for
    another count is refused before the call, with both counts."""
    from mjjoint.errors import MjjointError
    from mjjoint.native import element_laws

    scene = Scene(str(scene_path("head_neck.xml")))
    m, d = scene.model, scene.data
    mujoco.mj_forward(m, d)
    n = sum(len(lv.slots) for lv in scene.levels)
    assert element_laws(m, d, n).shape == (n, 2)
    for wrong in (n - 1, n + 1):
        with pytest.raises(MjjointError, match=rf"has {n} element tendons.*sized for {wrong} elements"):
            element_laws(m, d, wrong)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["c7t1.xml", "head_neck.xml"])
def test_a_pickled_scene_steps_in_another_process_as_here(name):
    """The picture and video renderers send (model, data) to a child process by pickle: the plugin must keep no
    per-data pointers that a copy of ``mjData``'s arrays would carry over (a plugin data pointer did, and the child
    crashed with SIGSEGV; the render tests then skipped as if no OpenGL backend rendered)."""
    import pickle

    scene = Scene(str(scene_path(name)))
    scene.reset()
    mujoco.mj_forward(scene.model, scene.data)
    code = ("import pickle, sys, mujoco, mjjoint\n"
            "m, d = pickle.loads(sys.stdin.buffer.read())\n"
            "mujoco.mj_forward(m, d)\n"
            "sys.stdout.buffer.write(d.qfrc_passive.tobytes())\n")
    child = subprocess.run([sys.executable, "-c", code], input=pickle.dumps((scene.model, scene.data)),
                           capture_output=True, timeout=120, check=False)
    assert child.returncode == 0, child.stderr.decode()[-2000:]
    np.testing.assert_array_equal(np.frombuffer(child.stdout), scene.data.qfrc_passive)
