"""Cases per second of a sweep: the reference's vectorised batch and the engine.

Run: ``python benchmarks/sweep_speed.py [--workers N] [--engine-cases M]``. Times, end to end
(case generation, the §5.1 preparation, the solve, outputs, Parquet parts and the final
compaction; the process pool included), a 2,000-case Latin-hypercube sweep of the default joint
under the shipped 100-step ramp with the reference's batch formulation: facet angle, load scale
and the A2/A5 constants of the three ligaments varied. Then the same kind of sweep with the
engine (quasi-static, one case per task, a process pool) on a few cases, and the reference's one-case
formulation (``full``) on as many. Prints all three, then the ratios measured in this one run:
``batch_vs_one_case: R`` (the batch's cases per second over the one-case solver's) and, last,
``batch_vs_engine: R`` (over the engine's quasi-static cases per second); absolute rates differ
between machines, these ratios much less.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from mjjoint.sweep.run import run_sweep
from mjjoint.sweep.spec import parse_spec


def description(samples: int, solver: dict, chunk: int) -> dict:
    ligaments = ("anterior_longitudinal_ligament", "posterior_longitudinal_ligament", "posterior_arch_ligaments")
    nominal = {"anterior_longitudinal_ligament": (489.0, 239.0), "posterior_longitudinal_ligament": (1181.0, 262.0),
               "posterior_arch_ligaments": (2362.0, 524.0)}
    params = [{"name": "alpha", "op": "facet_angle", "distribution": {"kind": "uniform", "low": -40.0, "high": -15.0}},
              {"name": "scale", "op": "load_scale", "distribution": {"kind": "uniform", "low": 0.5, "high": 1.2}}]
    for lig in ligaments:
        a2, a5 = nominal[lig]
        params.append({"path": f"elements.{lig}.constants[1]",
                       "distribution": {"kind": "uniform", "low": 0.85 * a2, "high": 1.15 * a2}})
        params.append({"path": f"elements.{lig}.constants[4]",
                       "distribution": {"kind": "uniform", "low": 0.5 * a5, "high": 1.5 * a5}})
    return {"name": "speed", "solver": solver, "parameters": params,
            "combine": {"rule": "latin_hypercube", "samples": samples, "seed": 7}, "run": {"chunk_size": chunk}}


def timed(spec, workers: int) -> tuple[float, int]:
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        done = run_sweep(spec, Path(tmp) / "results.parquet", workers=workers, progress=False)
        return time.perf_counter() - start, done.failed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--cases", type=int, default=2000)
    parser.add_argument("--engine-cases", type=int, default=8,
                        help="cases of the engine and one-case sweeps (end to end: their process pool start included)")
    args = parser.parse_args()
    start = time.perf_counter()
    spec = parse_spec(description(args.cases, {"kind": "reference", "formulation": "batch"},
                                  max(1, args.cases // (2 * args.workers))))
    parse_s = time.perf_counter() - start
    steps = len(spec.loads) - 1
    wall, failed = min(timed(spec, args.workers) for _ in range(2))
    rate = args.cases / wall
    print(f"reference batch: {args.cases} cases x {steps} steps (default joint, Latin hypercube of 8 parameters), "
          f"{args.workers} workers: {wall:.3f} s, {failed} failed; description and validation {parse_s:.3f} s")
    per_step = 1e6 * wall * args.workers / args.cases / steps
    print(f"  per case per step (wall x workers / cases / steps): {per_step:.2f} us")
    engine = parse_spec(description(args.engine_cases, {"kind": "engine"}, 1))
    e_wall, e_failed = timed(engine, args.workers)
    print(f"engine (quasi-static, process pool): {args.engine_cases} cases x {steps} steps, {args.workers} workers: "
          f"{e_wall:.2f} s, {e_failed} failed, {args.engine_cases / e_wall:.2f} cases/s")
    single = parse_spec(description(args.engine_cases, {"kind": "reference", "formulation": "full"}, 1))
    s_wall, s_failed = timed(single, args.workers)
    print(f"reference one case at a time (full): {args.engine_cases} cases, {args.workers} workers: {s_wall:.2f} s, "
          f"{s_failed} failed, {args.engine_cases / s_wall:.1f} cases/s")
    print(f"cases_per_s: {rate:.0f}")
    print(f"batch_vs_one_case: {rate / (args.engine_cases / s_wall):.0f}")
    print(f"batch_vs_engine: {rate / (args.engine_cases / e_wall):.0f}")


if __name__ == "__main__":
    main()
