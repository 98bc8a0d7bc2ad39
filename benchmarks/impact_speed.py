"""Wall time of one 300 ms impact of the shipped head-neck scene (``assets/head_neck.xml``) under the shipped NBDL
15 g pulse, at the impact run's default RK4 and time step, and the simulated-to-wall ratio. With ``--convergence``
it also runs the time steps 2e-5, 1e-5, 5e-6 s and prints the largest deviation of the head rotation and of the
upper-neck Fz and My from the finest run (the engine's dt convergence, docs/VALIDATION.md). Run:
``python benchmarks/impact_speed.py [--convergence]``; the last line is ``impact_wall_s: T``."""

import sys
import time

import numpy as np

from mjjoint.engine.scene import Scene
from mjjoint.impact.pulse import read_pulse
from mjjoint.impact.report import NBDL_PULSE
from mjjoint.impact.run import DEFAULT_TIMESTEP, run_impact
from mjjoint.resources import data_path, scene_path

STEPS = (2e-5, 1e-5, 5e-6)


def impact(timestep: float):
    pulse = read_pulse(data_path(NBDL_PULSE))
    scene = Scene(str(scene_path("head_neck.xml")))
    start = time.perf_counter()
    result = run_impact(scene, pulse, timestep=timestep)
    return result, time.perf_counter() - start


def main() -> None:
    if "--convergence" in sys.argv:
        runs = {dt: impact(dt)[0] for dt in STEPS}
        finest = runs[STEPS[-1]].columns
        for dt in STEPS[:-1]:
            c = runs[dt].columns
            dev = {k: float(np.max(np.abs(c[k] - finest[k]))) for k in ("head_rot_deg", "Fz", "My")}
            print(f"dt {dt:g} s vs {STEPS[-1]:g} s: head rotation {dev['head_rot_deg']:.3g} deg, "
                  f"Fz {dev['Fz']:.3g} N, My {dev['My']:.3g} N m; peak rotation "
                  f"{c['head_rot_deg'].max():.3f} deg (finest {finest['head_rot_deg'].max():.3f})")
    result, wall = impact(DEFAULT_TIMESTEP)
    simulated = float(result.columns["t"][-1])
    print(f"head_neck.xml, NBDL 15 g pulse: {simulated * 1e3:.0f} ms simulated, RK4 dt {DEFAULT_TIMESTEP:g} s, "
          f"{result.steps} steps, {wall / result.steps * 1e6:.0f} us per step (Python control callback and the "
          f"per-row output included); simulated/wall {simulated / wall:.3f}")
    print(f"impact_wall_s: {wall:.2f}")


if __name__ == "__main__":
    main()
