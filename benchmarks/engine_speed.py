"""Steps per second of the default scene with its full law (compiled callback) against
the same scene in the axial model with native springs only and no velocity term, and
the cost of one quasi-static load step. Run: ``python benchmarks/engine_speed.py``."""

import time
from pathlib import Path

import mujoco

from mjjoint.engine.quasistatic import solve_history
from mjjoint.engine.scene import Scene
from mjjoint.model.loads import read_loads
from mjjoint.resources import scene_path
from mjjoint.scene.configure import Options

ROOT = Path(__file__).resolve().parents[1]
SCENE = str(scene_path("c7t1.xml"))
STEPS = 100_000


def steps_per_second(scene: Scene, repeats: int = 5) -> float:
    m, d = scene.model, scene.data
    best = 0.0
    with scene:
        for _ in range(repeats):
            scene.reset()
            start = time.perf_counter()
            for _ in range(STEPS):
                mujoco.mj_step(m, d)
            best = max(best, STEPS / (time.perf_counter() - start))
    return best


def main() -> None:
    full = Scene(SCENE)
    native = Scene(SCENE, options=Options("axial", False, "dissipative", False))
    rates = {}
    for _ in range(2):  # interleave to share machine noise
        rates["full"] = max(rates.get("full", 0.0), steps_per_second(full))
        rates["native"] = max(rates.get("native", 0.0), steps_per_second(native))
    loads, _ = read_loads(None)  # the shipped ramp, in the scene's SI units
    with full:
        res = solve_history(full, loads)
    print(f"full law (component, dissipative, compiled callback): {rates['full']:.0f} steps/s")
    print(f"native springs only (axial, no velocity term):        {rates['native']:.0f} steps/s")
    print(f"quasi-static load step (default scene, equality facet): "
          f"{1e3 * res.wall_s / len(loads):.2f} ms per step ({len(loads)} steps, {res.wall_s:.2f} s)")
    print(f"full_law_vs_native: {rates['full'] / rates['native']:.3f}")


if __name__ == "__main__":
    main()
