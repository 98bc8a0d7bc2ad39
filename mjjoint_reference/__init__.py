"""mjjoint's independent quasi-static reference solver of Eddy's (1977) C7–T1 joint.

numpy and scipy only: this package never imports mjjoint or mujoco, so that a bug
shared with the engine cannot hide in the cross-check (DESIGN.md §2a).

Its modules live in rooms (subpackages) on floors, lowest first: the top level (errors,
compare), formats, law, joint, quasistatic, dynamic and batch, chain, head_neck; a
room imports only from its own room or from lower floors (DESIGN.md §2, the reference's
rooms).

Typical use::

    from mjjoint_reference import load_joint, load_loads, solve_history
    joint = load_joint("c7t1_paper.json")
    loads = load_loads("loads_ramp.csv", joint.units)
    history = solve_history(joint, loads, solver="full")
    history.write_csv("result.csv")
    dynamic = solve_dynamic(joint, loads)  # a joint with C7's "inertial" (MODEL.md §11.1, §17)
"""

import importlib

#: Public name → the submodule that defines it. Imported on first use (PEP 562), so that ``import
#: mjjoint_reference.errors`` (mjjoint's error types) or one solver does not load scipy's integrators.
_EXPORTS = {
    "ConvergenceError": "errors",
    "DynamicHistory": "dynamic.dynamic",
    "History": "quasistatic.history",
    "Inertial": "joint.inertial",
    "InputError": "errors",
    "Joint": "joint.joint",
    "Loads": "formats.io",
    "ModelRangeWarning": "errors",
    "ReferenceError_": "errors",
    "SolverModel": "joint.model",
    "compare_histories": "compare",
    "load_joint": "joint.joint",
    "load_loads": "formats.io",
    "parse_joint": "joint.joint",
    "solve_dynamic": "dynamic.dynamic",
    "solve_history": "quasistatic.solve",
    "write_csv_atomic": "formats.io",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    """A public name (imported from its submodule on first use) or a submodule."""
    if name in _EXPORTS:
        value = getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
        globals()[name] = value
        return value
    if not name.startswith("_"):
        try:
            return importlib.import_module(f".{name}", __name__)
        except ModuleNotFoundError as exc:
            if exc.name != f"{__name__}.{name}":
                raise
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
