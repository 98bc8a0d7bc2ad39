"""Speed of the dynamic reference's muscles on the shipped muscled neck (``assets/head_neck_muscle.xml``).

Run: ``python benchmarks/muscle_reference_speed.py``. Times, in one run, the 36 muscles' forces and activation rates
at one state evaluated one muscle at a time (``Muscle.force``, ``Muscle.activation_rate``, as the reference did
before) against all at once (``MuscleBank``, what it does now), checks that both give the same numbers, and times
the reference's static start (about 6,000 right-hand sides). Prints per-evaluation times, the ratio, and last
``static_start_s: T``.
"""

from __future__ import annotations

import time
import timeit

import numpy as np

from mjjoint.check.impact import head_neck_description, reference_impact
from mjjoint.engine.scene import Scene
from mjjoint.resources import data_path, scene_path
from mjjoint_reference.head_neck.muscles import parse_muscles


def main() -> None:
    scene = Scene(str(scene_path("head_neck_muscle.xml")))
    description = head_neck_description(scene.model)
    bodies = tuple({p["body"] for m in description["muscles"]["set"] for p in m["path"]})
    muscles = parse_muscles(description["muscles"], bodies)
    laws, bank = [m.law for m in muscles.muscles], muscles.bank
    rng = np.random.default_rng(0)
    lengths = np.array([m.tendon_length_m + m.optimal_length_m for m in laws]) * rng.uniform(0.9, 1.1, len(laws))
    speeds, act, ctrl = rng.uniform(-0.2, 0.2, len(laws)), rng.uniform(0, 1, len(laws)), rng.uniform(0, 1, len(laws))

    def one_by_one():
        return (np.array([m.force(x, v, a) for m, x, v, a in zip(laws, lengths, speeds, act, strict=True)]),
                np.array([m.activation_rate(u, a) for m, u, a in zip(laws, ctrl, act, strict=True)]))

    def at_once():
        return bank.forces(lengths, speeds, act), bank.activation_rates(ctrl, act)

    same = all(np.array_equal(a, b) for a, b in zip(one_by_one(), at_once(), strict=True))
    n = 200
    loop = min(timeit.repeat(one_by_one, number=n, repeat=5)) / n
    bulk = min(timeit.repeat(at_once, number=n, repeat=5)) / n
    print(f"{len(laws)} muscles, forces and activation rates at one state (same numbers: {same})")
    print(f"one_by_one_us: {loop * 1e6:.1f}")
    print(f"at_once_us: {bulk * 1e6:.1f}")
    print(f"one_by_one_over_at_once: {loop / bulk:.1f}")
    start = time.perf_counter()
    reference_impact(description, data_path("neck/nbdl_15g/pulse_t1_mean.csv"), duration=0.0)
    print(f"static_start_s: {time.perf_counter() - start:.1f}")


if __name__ == "__main__":
    main()
