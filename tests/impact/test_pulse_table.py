"""T1's drive from the scene's pulse table (the engine plugin, no Python in the step) against MuJoCo's control
callback in Python (mjjoint/impact/run.py, mjjoint/engine/native/tissue.c)."""

import mujoco
import numpy as np
import pytest

from mjjoint.engine.scene import Scene
from mjjoint.impact.pulse import Pulse, read_pulse
from mjjoint.impact.report import NBDL_PULSE
from mjjoint.impact.run import ImpactCase, run_impact
from mjjoint.resources import data_path, scene_path
from mjjoint.scene.head_neck import PULSE_TABLE, PULSE_TABLE_ROWS


def _scene() -> Scene:
    return Scene(str(scene_path("head_neck.xml")))


def _turning_pulse() -> Pulse:
    """20 ms: x to −10 g, z to 3 g (linear rows) while T1 turns by 0.1 rad along a spline with curvature."""
    t = np.linspace(0.0, 0.02, 41)
    s = t / 0.02
    return Pulse(t, -98.0665 * s, 29.41995 * s, 0.1 * s**2 * (3.0 - 2.0 * s))


@pytest.mark.slow
@pytest.mark.parametrize("integrator", ["RK4", "Euler"])
def test_the_table_driven_run_is_the_callback_run(integrator):
    """Every output column at every row. Measured: bit-identical (0); the bound allows rounding where a compiler
    contracts multiply-adds."""
    pulse = _turning_pulse()
    table = run_impact(_scene(), pulse, integrator=integrator)
    callback = run_impact(_scene(), pulse, integrator=integrator, drive="callback")
    assert table.columns.keys() == callback.columns.keys()
    c = callback.columns
    assert c["T1_rot_deg"][-1] == pytest.approx(np.degrees(0.1), rel=1e-2) and np.max(np.abs(c["head_rot_deg"])) > 0.5
    for key, ref in c.items():
        scale = max(1e-300, float(np.max(np.abs(ref))))
        assert np.max(np.abs(table.columns[key] - ref)) <= 1e-12 * scale, key
    assert table.steps == callback.steps == 2000


def test_the_table_is_disarmed_after_the_run_and_holds_the_pulse():
    scene = _scene()
    pulse = read_pulse(data_path(NBDL_PULSE))
    run_impact(scene, pulse, duration=0.001)
    tab = scene.model.numeric(PULSE_TABLE).data
    assert tab[0] == 0.0 and tab[1] == len(pulse.t)
    # unarmed, a forward evaluation applies nothing to T1
    mujoco.mj_forward(scene.model, scene.data)
    base = [scene.model.jnt_dofadr[scene.model.joint(n).id] for n in ("T1_x", "T1_z", "T1_rot")]
    scene.data.qfrc_applied[:] = 0.0
    mujoco.mj_forward(scene.model, scene.data)
    np.testing.assert_array_equal(scene.data.qfrc_applied[base], 0.0)


def test_a_pulse_longer_than_the_table_runs_on_the_callback():
    n = PULSE_TABLE_ROWS + 1
    t = np.linspace(0.0, 0.01, n)
    long = Pulse(t, np.zeros(n), np.zeros(n), np.zeros(n))
    case = ImpactCase(_scene(), long, duration=0.0)
    assert case.table is None and case.callback is not None
    short = ImpactCase(_scene(), Pulse(t[:10], np.zeros(10), np.zeros(10), np.zeros(10)), duration=0.0)
    assert short.table is not None and short.callback is None


def test_the_plugins_element_laws_are_the_python_evaluation():
    """``Scene.states(native_laws=True)`` (the plugin's law forces, one call) against the law evaluated in Python
    from MuJoCo's Jacobians, after 20 ms of the pulse (every element moving)."""
    scene = _scene()
    run_impact(scene, read_pulse(data_path(NBDL_PULSE)), duration=0.02, integrator="Euler")
    mujoco.mj_forward(scene.model, scene.data)
    python, native = scene.states(), scene.states(native_laws=True)
    scale = max(float(np.max(np.abs(s.law_forces))) for s in python)
    assert scale > 10.0
    for a, b in zip(python, native, strict=True):
        assert np.max(np.abs(a.law_forces - b.law_forces)) <= 1e-12 * scale
        assert np.max(np.abs(a.forces - b.forces)) <= 1e-12 * scale
        assert a.F8 == b.F8 and a.gamma == b.gamma
