"""Speed of the reference solver per quasi-static load step on the default ramp.

Run: ``python benchmarks/reference_speed.py``. Times, in one run, the full 31-unknown
Newton solver and the reduced formulation per time step of the 100-step ramp on the
default C7–T1 joint (component model, dissipative velocity term; everything
``solve_history`` does per step, diagnostics included), and one 31×31
``numpy.linalg.solve`` on the solver's own Jacobian, and prints the ratios. The last
line is ``full_step_ms: T`` (best of several repeats).
"""

from __future__ import annotations

import time
import timeit

import numpy as np

from mjjoint.resources import DEFAULT_JOINT, LOADS_RAMP, data_path
from mjjoint_reference import load_joint, load_loads, solve_history
from mjjoint_reference.joint.model import SolverModel
from mjjoint_reference.quasistatic.full import FullSystem
from mjjoint_reference.quasistatic.step import StepInput


def per_step_ms(joint, loads, solver: str, model, repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        history = solve_history(joint, loads, solver, model=model)
        best = min(best, time.perf_counter() - start)
        if not history.ok:
            raise SystemExit(f"{solver} solver failed: {history.failure}")
    return 1e3 * best / len(loads)


def main() -> None:
    joint = load_joint(data_path(DEFAULT_JOINT))
    loads = load_loads(data_path(LOADS_RAMP), joint.units)
    start = time.perf_counter()
    model = SolverModel(joint, loads.row(0))
    build_ms = 1e3 * (time.perf_counter() - start)
    full = per_step_ms(joint, loads, "full", model, repeats=15)
    reduced = per_step_ms(joint, loads, "reduced", model, repeats=3)
    system = FullSystem(model)
    m = model.law.a.shape[0]
    _, J, _ = system.evaluate(model.z0, StepInput(loads.row(1), 500.0, np.zeros(m), np.zeros(m)))
    rhs = np.ones(J.shape[0])
    n = 20000
    solve_us = 1e6 * min(timeit.repeat(lambda: np.linalg.solve(J, rhs), number=n, repeat=5)) / n
    print(f"default joint, {len(loads)}-step ramp, {J.shape[0]} unknowns, element model {joint.element_model}, "
          f"velocity {joint.law_form}")
    print(f"model preparation (section 5.1, reference vectors): {build_ms:.2f} ms, once per joint")
    print(f"full solver:    {full:.4f} ms per step")
    print(f"reduced solver: {reduced:.4f} ms per step")
    print(f"one {J.shape[0]}x{J.shape[0]} numpy.linalg.solve: {solve_us:.2f} us")
    print(f"ratio full step / linalg.solve: {1e3 * full / solve_us:.1f}")
    print(f"ratio reduced / full: {reduced / full:.1f}")
    print(f"full_step_ms: {full:.4f}")


if __name__ == "__main__":
    main()
