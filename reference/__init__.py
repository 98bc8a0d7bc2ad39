"""mjjoint's independent quasi-static reference solver of Eddy's (1977) C7–T1 joint.

numpy and scipy only: this package never imports mjjoint or mujoco, so that a bug
shared with the engine cannot hide in the cross-check (DESIGN.md §3).

Typical use::

    from mjjoint_reference import load_joint, load_loads, solve_history
    joint = load_joint("c7t1_paper.json")
    loads = load_loads("loads_ramp.csv", joint.units)
    history = solve_history(joint, loads, solver="full")
    history.write_csv("result.csv")
    dynamic = solve_dynamic(joint, loads)  # a joint with C7's "inertial" (MODEL.md §11.1, §17)
"""

from .compare import compare_histories
from .dynamic import DynamicHistory, solve_dynamic
from .errors import ConvergenceError, InputError, ModelRangeWarning, ReferenceError_
from .history import History
from .inertial import Inertial
from .io import Loads, load_loads, write_csv_atomic
from .joint import Joint, load_joint, parse_joint
from .model import SolverModel
from .solve import solve_history

__all__ = [
    "ConvergenceError",
    "DynamicHistory",
    "History",
    "Inertial",
    "InputError",
    "Joint",
    "Loads",
    "ModelRangeWarning",
    "ReferenceError_",
    "SolverModel",
    "compare_histories",
    "load_joint",
    "load_loads",
    "parse_joint",
    "solve_dynamic",
    "solve_history",
    "write_csv_atomic",
]
