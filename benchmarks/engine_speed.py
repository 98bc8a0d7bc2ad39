"""Steps per second of the default scene with its full law (the engine plugin ``mjjoint.tissue``) against
the same scene in the axial model with native springs only and no velocity term; the plugin against the
global passive callback that ran the same C law before it (the scene as MuJoCo loads it, and the same
MJCF without its plugin instance under ``mujoco.set_mjcb_passive``: steps per second, and the largest
difference of ``qfrc_passive`` along the same trajectory, relative to its largest value); and the cost
of one quasi-static load step against the reference's full solver on the same history (the shipped
ramp, default joint), interleaved in one run (best of several repeats each). Run:
``python benchmarks/engine_speed.py``. It prints ``plugin_vs_callback: R`` (steps/s of the plugin over
the callback's), and its last line is ``quasistatic_vs_reference: R`` (engine quasi-static step /
reference full step; target R <= 3)."""

import contextlib
import time
from pathlib import Path

import mujoco
import numpy as np
from passive_baseline import PassiveForces, without_plugin  # benchmarks/passive_baseline.py

from mjjoint.engine.quasistatic import solve_history
from mjjoint.engine.scene import Scene
from mjjoint.model.loads import read_loads
from mjjoint.resources import DEFAULT_JOINT, LOADS_RAMP, data_path, scene_path
from mjjoint.scene.configure import Options
from mjjoint_reference import load_joint, load_loads
from mjjoint_reference import solve_history as reference_history
from mjjoint_reference.joint.model import SolverModel

ROOT = Path(__file__).resolve().parents[1]
SCENE = str(scene_path("c7t1.xml"))
STEPS = 100_000
QS_REPEATS = 15


def steps_per_second(scene: Scene, repeats: int = 5) -> float:
    m, d = scene.model, scene.data
    best = 0.0
    for _ in range(repeats):
        scene.reset()
        start = time.perf_counter()
        for _ in range(STEPS):
            mujoco.mj_step(m, d)
        best = max(best, STEPS / (time.perf_counter() - start))
    return best


def raw_steps_per_second(model: mujoco.MjModel, callback: bool, repeats: int = 5) -> float:
    """Steps per second of a model as MuJoCo loads it, from home, with or without the global callback."""
    d = mujoco.MjData(model)
    best = 0.0
    with PassiveForces() if callback else contextlib.nullcontext():
        for _ in range(repeats):
            mujoco.mj_resetDataKeyframe(model, d, model.key("home").id)
            start = time.perf_counter()
            for _ in range(STEPS):
                mujoco.mj_step(model, d)
            best = max(best, STEPS / (time.perf_counter() - start))
    return best


def force_deviation(plugin: mujoco.MjModel, bare: mujoco.MjModel, steps: int = 2000) -> float:
    """max |qfrc_passive(plugin) − qfrc_passive(callback)| / max |qfrc_passive(plugin)| over ``steps`` steps
    from the same perturbed state (C7 flexed 0.01 rad and moving), each model on its own trajectory."""
    d1, d2 = mujoco.MjData(plugin), mujoco.MjData(bare)
    worst, scale = 0.0, 0.0
    with PassiveForces():
        for m, d in ((plugin, d1), (bare, d2)):
            mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
            d.qpos[m.joint("C7_rot").qposadr[0]] += 0.01
            d.qvel[m.joint("C7_rot").dofadr[0]] = 0.5
        for _ in range(steps):
            mujoco.mj_step(plugin, d1)
            mujoco.mj_step(bare, d2)
            worst = max(worst, float(np.abs(d1.qfrc_passive - d2.qfrc_passive).max()))
            scale = max(scale, float(np.abs(d1.qfrc_passive).max()))
    return worst / scale


def quasistatic_ms(repeats: int = QS_REPEATS) -> tuple[float, float, int]:
    """Best ms per load step of the engine's quasi-static solve and of the reference's full
    solver on the shipped ramp, interleaved; and the number of load steps."""
    scene = Scene(SCENE)
    loads, _ = read_loads(None)  # the shipped ramp, in the scene's SI units
    joint = load_joint(data_path(DEFAULT_JOINT))
    ref_loads = load_loads(data_path(LOADS_RAMP), joint.units)
    model = SolverModel(joint, ref_loads.row(0))
    engine, reference = float("inf"), float("inf")
    for _ in range(repeats):
        res = solve_history(scene, loads)
        if not res.columns["converged"].all():
            raise SystemExit("engine: a quasi-static load step did not converge")
        engine = min(engine, res.wall_s)
        start = time.perf_counter()
        history = reference_history(joint, ref_loads, "full", model=model)
        reference = min(reference, time.perf_counter() - start)
        if not history.ok:
            raise SystemExit(f"reference: {history.failure}")
    if len(loads) != len(ref_loads):
        raise SystemExit("engine and reference histories differ in length")
    return 1e3 * engine / len(loads), 1e3 * reference / len(loads), len(loads)


def main() -> None:
    full = Scene(SCENE)
    native = Scene(SCENE, options=Options("axial", False, "dissipative", False))
    rates = {}
    for _ in range(2):  # interleave to share machine noise
        rates["full"] = max(rates.get("full", 0.0), steps_per_second(full))
        rates["native"] = max(rates.get("native", 0.0), steps_per_second(native))
    plugin_model, bare_model = mujoco.MjModel.from_xml_path(SCENE), without_plugin(SCENE)
    for _ in range(2):
        rates["plugin"] = max(rates.get("plugin", 0.0), raw_steps_per_second(plugin_model, False))
        rates["callback"] = max(rates.get("callback", 0.0), raw_steps_per_second(bare_model, True))
    deviation = force_deviation(plugin_model, bare_model)
    engine, reference, steps = quasistatic_ms()
    print(f"full law (component, dissipative, engine plugin):     {rates['full']:.0f} steps/s")
    print(f"native springs only (axial, no velocity term):        {rates['native']:.0f} steps/s")
    print(f"quasi-static load step, {steps}-row ramp, default scene, equality facet: engine {engine:.3f} ms, "
          f"reference full solver {reference:.3f} ms (best of {QS_REPEATS}, interleaved)")
    print(f"c7t1.xml as MuJoCo loads it: engine plugin {rates['plugin']:.0f} steps/s, the same MJCF without it "
          f"under the global callback {rates['callback']:.0f} steps/s; qfrc_passive differs by {deviation:.1e} "
          "of its largest value over 2000 steps")
    print(f"full_law_vs_native: {rates['full'] / rates['native']:.3f}")
    print(f"plugin_vs_callback: {rates['plugin'] / rates['callback']:.3f}")
    print(f"quasistatic_vs_reference: {engine / reference:.2f}")


if __name__ == "__main__":
    main()
