"""Cost per quasi-static load step of chains of 1, 2, 4, 8 and 16 levels (issue 5).

Run: ``python benchmarks/chain_speed.py``. The chain of n levels is n copies of the
default C7–T1 level stacked as in docs/CHAIN.md §6 (``chain_stack.stacked_chain``; one
level is exactly the default joint), under the proposed ramp (``loads_ramp.csv``) at the
top vertebra, component model, dissipative velocity term. The time per step is that of
everything ``solve_chain_history`` (reference) or ``mjjoint.engine.quasistatic.solve_history``
(engine, the chain's MuJoCo scene with parabolic facets, equality mode) does, best of
several repeats. The last line is
``levels16_vs_1: R``, the larger of the reference's and the engine's ratio of the cost per
step at 16 levels to that at 1 level (target R <= 20).
"""

from __future__ import annotations

import json
import time

import mujoco
import numpy as np

from mjjoint import units
from mjjoint.engine.quasistatic import solve_history
from mjjoint.engine.scene import Scene
from mjjoint.resources import LOADS_RAMP, data_path
from mjjoint.scene.build import scene_xml
from mjjoint.scene.chain import build_chain_spec, top_loads
from mjjoint.scene.chain import parse_chain as engine_chain
from mjjoint_reference import load_loads
from mjjoint_reference.chain.chain_description import parse_chain
from mjjoint_reference.chain.chain_history import solve_chain_history
from mjjoint_reference.chain.chain_loads import ChainLoads
from mjjoint_reference.chain.chain_model import ChainModel
from mjjoint_reference.chain.chain_stack import stacked_chain

LEVELS = (1, 2, 4, 8, 16)
REPEATS = 3


def reference_ms_per_step(n: int, joint: dict, loads) -> tuple[float, float]:
    """Best time per load step [ms] and mean Newton iterations per step, chain of ``n`` levels."""
    chain = parse_chain(stacked_chain(joint, [f"V{k}" for k in range(n + 1)]))
    chain_loads = ChainLoads.at_top(loads, chain)
    model = ChainModel(chain, chain_loads.row(0))
    best = float("inf")
    for _ in range(REPEATS):
        start = time.perf_counter()
        history = solve_chain_history(chain, chain_loads, model=model)
        best = min(best, time.perf_counter() - start)
        if not history.ok:
            raise SystemExit(f"{n} levels: {history.failure}")
    iterations = history.columns["iterations"].mean()
    return 1e3 * best / len(chain_loads), float(iterations)


def engine_ms_per_step(n: int, joint: dict, loads) -> tuple[float, float]:
    """Best time per quasi-static load step [ms] of the engine and its mean Newton iterations per step.

    The same chain as :func:`reference_ms_per_step`, built as a MuJoCo scene
    (:func:`mjjoint.scene.chain.build_chain_spec`, polynomial facets: exact followers in
    equality mode), solved by :func:`mjjoint.engine.quasistatic.solve_history`.
    """
    chain = engine_chain(stacked_chain(joint, [f"V{k}" for k in range(n + 1)]))
    table = np.column_stack([loads.t, loads.F13, loads.F23, loads.M3])
    si = units.loads(table, joint["units"], units.SI)
    loads0 = top_loads(n, si[0, 1:])
    model = mujoco.MjModel.from_xml_string(scene_xml(build_chain_spec(chain, loads0)))
    rows = np.column_stack([si[:, 0], np.zeros((len(si), 3 * (n - 1))), si[:, 1:]])
    scene = Scene(model)
    best = float("inf")
    for _ in range(REPEATS):
        result = solve_history(scene, rows)
        best = min(best, result.wall_s)
        if not result.columns["converged"].all():
            raise SystemExit(f"engine, {n} levels: a load step did not converge")
    return 1e3 * best / len(rows), float(result.columns["iterations"].mean())


def main() -> None:
    with open(data_path("c7t1_paper.json"), encoding="utf-8") as fh:
        joint = json.load(fh)
    loads = load_loads(data_path(LOADS_RAMP), joint["units"])
    rows = []
    for n in LEVELS:
        ms, iterations = reference_ms_per_step(n, joint, loads)
        rows.append((n, ms, iterations, *engine_ms_per_step(n, joint, loads)))
    print(f"cost per quasi-static load step, {len(loads)}-row ramp at the top vertebra, component model")
    print(f"{'levels':>6} {'reference ms':>13} {'Newton it.':>10} {'engine ms':>10} {'Newton it.':>10}")
    for n, ms, iterations, engine, engine_iterations in rows:
        print(f"{n:>6} {ms:>13.3f} {iterations:>10.2f} {engine:>10.3f} {engine_iterations:>10.2f}")
    ratios = {"reference": rows[-1][1] / rows[0][1], "engine": rows[-1][3] / rows[0][3]}
    for name, ratio in ratios.items():
        print(f"{name} ratio, 16 levels to 1: {ratio:.2f}")
    print(f"levels16_vs_1: {max(ratios.values()):.2f}")


if __name__ == "__main__":
    main()
