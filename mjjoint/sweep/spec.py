"""The sweep description (TOML or JSON): what varies, how cases combine, which solver, what to keep.

Format (schema ``mjjoint-sweep/1``; every key but ``parameters`` has a default)::

    schema = "mjjoint-sweep/1"
    name = "example"
    joint = "c7t1_paper.json"      # joint JSON: a path (relative to this file) or a shipped data file
    loads = "loads_ramp.csv"       # loads CSV, likewise
    units = "lb-in-s"              # units of this description's values (default: the joint's); the joint
                                   #   and the loads are converted to them (mjjoint.units.read_in)

    [solver]
    kind = "reference"             # "reference" or "engine"
    formulation = "batch"          # reference: "batch" (vectorised), "full" or "reduced" (one case at a time);
                                   # engine: "quasistatic" (one case at a time) or "dynamic" (mj_step, a
                                   #   chunk's cases together on native threads)
    facet = "equality"             # engine: facet mode ("equality" or "contact")
    timestep = 1e-5                # engine "dynamic" only: the MuJoCo time step [s] (default EULER_TIMESTEP)
    integrator = "Euler"           # engine "dynamic" only: "Euler", "implicitfast" or "RK4"
    options = {element_model = "component", velocity_form = "dissipative"}   # physics, every case

    [combine]
    rule = "grid"                  # "grid", "zip", "one_at_a_time" or "latin_hypercube" (mjjoint.sweep.combine)
    samples = 100                  # latin_hypercube only
    seed = 1                       # latin_hypercube only (scipy.stats.qmc.LatinHypercube)

    [[parameters]]
    name = "alpha"
    op = "facet_angle"             # or path = "elements.posterior_longitudinal_ligament.constants[4]"
    values = [-15, -22, -35]       # or range = {start, stop, num} (or step), or
                                   #    distribution = {kind = "uniform", low, high} | {kind = "normal", mean, sd}
    base = -22                     # base-case value (default: the base joint's own; load_scale 1)
    min = -60                      # optional bounds every value must respect
    max = 60

    [outputs]
    summary = ["peak_gamma_deg", "peak_F8", "min_ligament_margin"]   # :data:`mjjoint.sweep.outputs.OUTPUTS`
    histories = ["gamma_deg"]      # optional whole histories kept per case

    [sensitivity]
    step = 0.01                    # optional: add the base case and base·(1 ± step) of every numeric parameter

    [run]
    chunk_size = 250               # cases per unit of work (and per part file)

Parameters apply in the order given, to the base joint with ``solver.options`` applied. Paths
and operations are :mod:`mjjoint.sweep.ops`'s. Everything is validated by :func:`parse_spec`
before any case runs: unknown keys, a path that names nothing, a value of the wrong type or
outside its bounds or outside what the joint allows (each distinct value, or the extremes of a
numeric one, is applied alone to the base joint, which must parse and have its section 5.1
state), an empty list or grid, an unknown output.
"""

from __future__ import annotations

import copy
import hashlib
import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import tomllib

from mjjoint import units as unit_conversion
from mjjoint.errors import InputError
from mjjoint.model.loads import read_loads
from mjjoint.resources import data_path
from mjjoint.scene.load import check_not_a_description
from mjjoint.sweep.combine import RULES, Case
from mjjoint.sweep.combine import cases as designed_cases
from mjjoint.sweep.ops import OPERATIONS, apply_change, base_value, resolve_path
from mjjoint.sweep.outputs import OUTPUTS, check_history_name
from mjjoint.sweep.parameters import Parameter, finite_number, parse_values
from mjjoint_reference import InputError as ReferenceInputError
from mjjoint_reference import parse_joint
from mjjoint_reference.formats.io import read_json
from mjjoint_reference.joint.model import SolverModel

__all__ = ["SCHEMA", "Case", "Parameter", "SweepSpec", "load_spec", "parse_spec"]

SCHEMA = "mjjoint-sweep/1"
SOLVERS = {"reference": ("batch", "full", "reduced"), "engine": ("quasistatic", "dynamic")}
#: Physics options of ``solver.options`` and where they live in the joint description.
PHYSICS = {"element_model": ("element_model",), "trig": ("trig",), "slack": ("slack",),
           "velocity_enabled": ("velocity", "enabled"), "velocity_form": ("velocity", "form"),
           "velocity_scheme": ("velocity", "scheme")}
_KEYS = {"(top level)": {"schema", "name", "description", "joint", "loads", "units", "solver", "combine",
                         "parameters", "outputs", "sensitivity", "run"},
         "solver": {"kind", "formulation", "facet", "options", "timestep", "integrator"},
         "combine": {"rule", "samples", "seed"},
         "outputs": {"summary", "histories"}, "sensitivity": {"step"}, "run": {"chunk_size"},
         "parameter": {"name", "path", "op", "values", "range", "distribution", "base", "min", "max"}}
DYNAMIC_INTEGRATORS = ("Euler", "implicitfast", "RK4")
"""Integrators of an engine-dynamic sweep, the first the default (its native-thread batches step the load table with
``mj_step``, whose drives act at every stage, RK4's four included;
:data:`mjjoint.engine.dynamic_batch.BATCH_INTEGRATORS`, checked equal by the tests)."""
DYNAMIC_TIMESTEP = 1e-5
"""The default MuJoCo time step of an engine-dynamic sweep [s] (:data:`mjjoint.engine.dynamic.EULER_TIMESTEP`,
checked equal by the tests)."""
MIN_TIMESTEP = 1e-7
"""The shortest time step an engine-dynamic sweep accepts [s] (2e6 steps for the 0.2 s ramp); the longest is
the load table's shortest interval."""
DEFAULT_OUTPUTS = ("peak_gamma_deg", "final_gamma_deg", "delta_x23", "delta_x32", "peak_F8", "min_F8",
                   "peak_ligament_force", "min_ligament_margin")


@dataclass(frozen=True, kw_only=True)
class SweepSpec:
    """A validated sweep description (:func:`parse_spec`)."""

    name: str
    joint: dict
    loads: np.ndarray
    parameters: tuple[Parameter, ...]
    rule: str
    samples: int | None
    seed: int | None
    solver: str
    formulation: str
    facet: str
    options: dict
    timestep: float | None
    """MuJoCo time step [s] of an engine-dynamic sweep (None for the other formulations)."""
    integrator: str | None
    """MuJoCo integrator of an engine-dynamic sweep (None for the other formulations)."""
    outputs: tuple[str, ...]
    histories: tuple[str, ...]
    sensitivity_step: float | None
    chunk_size: int
    cases: tuple[Case, ...] = field(repr=False)
    description: dict = field(repr=False)
    base_joint: dict = field(repr=False)
    """The base joint with ``solver.options`` applied (shared by the cases' joints: not to be changed)."""
    notices: tuple[str, ...] = field(default=(), repr=False, compare=False)
    """What the units rule did (:func:`mjjoint.units.read_in`): one line per file, for the user."""

    def case_inputs(self, case: Case) -> tuple[dict, np.ndarray]:
        """The joint description and the loads table ``(K, 4)`` of ``case``."""
        joint, loads = self.base_joint, self.loads
        for p in self.parameters:
            joint, loads = apply_change(joint, loads, path=p.path, op=p.op, value=case.values[p.name])
        return joint, loads

    @property
    def fingerprint(self) -> str:
        """SHA-256 of the description, the base joint and the loads: what the results depend on."""
        text = json.dumps({"description": self.description, "joint": self.joint, "loads": self.loads.tolist()},
                          sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()

    @property
    def units(self) -> str:
        return str(self.joint["units"])


def with_physics(joint: dict, options: dict) -> dict:
    """A copy of ``joint`` with the physics options set (:data:`PHYSICS` keys)."""
    out = copy.deepcopy(joint)
    for key, value in options.items():
        *parents, leaf = PHYSICS[key]
        node = out
        for p in parents:
            node = node.setdefault(p, {})
        node[leaf] = value
    return out


def _check_keys(obj: dict, allowed: str, where: str) -> None:
    if not isinstance(obj, dict):
        raise InputError(where, "a table (object)", obj)
    unknown = sorted(set(obj) - _KEYS[allowed])
    if unknown:
        raise InputError(f"{where}.{unknown[0]}" if where != "(top level)" else unknown[0],
                         f"one of the keys {sorted(_KEYS[allowed])}", obj[unknown[0]])


def _file(value: Any, where: str, base_dir: Path) -> Path:
    if not isinstance(value, str) or not value:
        raise InputError(where, "a file path or the name of a shipped data file", value)
    path = base_dir / value
    if path.is_file():
        return path
    try:
        return data_path(value)
    except FileNotFoundError:
        raise InputError(where, f"an existing file (relative to {base_dir}) or a shipped data file", value) from None


def _parameter(spec: Any, i: int, joint: dict) -> Parameter:
    where = f"parameters[{i}]"
    _check_keys(spec, "parameter", where)
    if ("path" in spec) == ("op" in spec):
        raise InputError(where, "exactly one of 'path' (into the joint description) and 'op'", spec)
    path, op = spec.get("path"), spec.get("op")
    if op is not None and op not in OPERATIONS:
        raise InputError(f"{where}.op", f"one of {tuple(OPERATIONS)}", op)
    if path is not None:
        if not isinstance(path, str):
            raise InputError(f"{where}.path", "a path string", path)
        try:
            resolve_path(joint, path)
        except InputError as exc:
            raise InputError(f"{where}.path", f"a path that names a field of the base joint ({exc})", path) from None
    name = spec.get("name", path or op)
    if not isinstance(name, str) or not name:
        raise InputError(f"{where}.name", "a non-empty string", name)
    values, distribution = parse_values(spec, where)
    base = spec["base"] if "base" in spec else base_value(joint, path=path, op=op)
    return Parameter(name=name, values=values, distribution=distribution, base=base, path=path, op=op)


def _bounds(spec: dict, p: Parameter, values: list, where: str) -> None:
    for key, ok in (("min", lambda v, b: v >= b), ("max", lambda v, b: v <= b)):
        if key in spec:
            bound = finite_number(spec[key], f"{where}.{key}")
            bad = [v for v in values if not ok(v, bound)]
            if bad:
                raise InputError(f"{where}.values", f"values {'>=' if key == 'min' else '<='} {bound} "
                                 f"({key} of parameter '{p.name}')", bad[0])


def _check_value(spec: SweepSpec, p: Parameter, value: Any, where: str) -> None:
    """Apply ``value`` alone to the base joint: it must parse and have its section 5.1 state."""
    try:
        joint, loads = apply_change(spec.base_joint, spec.loads, path=p.path, op=p.op, value=value)
        SolverModel(parse_joint(joint), tuple(loads[0, 1:]))
    except (InputError, ReferenceInputError) as exc:
        raise InputError(where, f"a value the joint allows ({exc})", value) from None


def parse_spec(obj: Any, base_dir: str | Path = ".") -> SweepSpec:
    """Validate a sweep description (the parsed TOML/JSON object) and build its cases.

    Each section has its own check (:func:`_inputs`, :func:`_solver`, :func:`_combine`,
    :func:`_parameters`, :func:`_outputs`, :func:`_sensitivity`, :func:`_chunk_size`); then the
    cases are designed and every value a case will use is checked against the joint.

    Parameters
    ----------
    obj : dict
        The description.
    base_dir : path-like
        Directory that relative ``joint`` and ``loads`` paths start from.

    Raises
    ------
    InputError
        For the first problem found, naming the field; no case has run.
    """
    check_not_a_description(obj, "a sweep description", SCHEMA, "docs/SWEEP.md")
    _check_keys(obj, "(top level)", "(top level)")
    if obj.get("schema", SCHEMA) != SCHEMA:
        raise InputError("schema", f"'{SCHEMA}'", obj.get("schema"))
    joint_path, joint, loads, notices = _inputs(obj, Path(base_dir))
    kind, formulation, facet, options = _solver(obj.get("solver", {}), joint)
    timestep, integrator = _stepping(obj.get("solver", {}), kind, formulation, loads)
    rule, samples, seed = _combine(obj.get("combine", {}))
    base_joint = with_physics(joint, options)
    parameters = _parameters(obj.get("parameters"), base_joint, rule)
    summary, histories = _outputs(obj.get("outputs", {}))
    step = _sensitivity(obj)
    chunk = _chunk_size(obj.get("run", {}), formulation)
    name = obj.get("name", "sweep")
    solver = {"kind": kind, "formulation": formulation, "facet": facet, "options": options}
    if timestep is not None:  # only dynamic sweeps carry them: the other sweeps' fingerprints are unchanged
        solver |= {"timestep": timestep, "integrator": integrator}
    description = {"schema": SCHEMA, "name": name, "joint": str(joint_path.name), "loads": str(obj.get(
        "loads", "loads_ramp.csv")), "solver": solver,
        "combine": {"rule": rule, "samples": samples, "seed": seed},
        "parameters": [{"name": p.name, "path": p.path, "op": p.op, "values": list(p.values) if p.values else None,
                        "distribution": p.distribution, "base": p.base} for p in parameters],
        "outputs": {"summary": summary, "histories": histories}, "sensitivity_step": step, "chunk_size": chunk}
    spec = SweepSpec(name=str(name), joint=joint, loads=loads, parameters=parameters, rule=rule, samples=samples,
                     seed=seed, solver=kind, formulation=formulation, facet=facet, options=dict(options),
                     timestep=timestep, integrator=integrator,
                     outputs=tuple(summary), histories=tuple(histories), sensitivity_step=step, chunk_size=chunk,
                     cases=tuple(designed_cases(parameters, rule, samples, seed, step, where="combine.rule")),
                     description=description, base_joint=base_joint, notices=notices)
    _check_case_values(spec, obj["parameters"])
    return spec


def _inputs(obj: Mapping[str, Any], base_dir: Path) -> tuple[Path, dict, np.ndarray, tuple[str, ...]]:
    """``joint``, ``loads`` and ``units``: the joint file, its description and the loads table ``(K, 4)``,
    both in the description's units (the units rule, :func:`mjjoint.units.read_in`), and the notices."""
    joint_path = _file(obj.get("joint", "c7t1_paper.json"), "joint", base_dir)
    loads_path = _file(obj.get("loads", "loads_ramp.csv"), "loads", base_dir)
    try:
        joint = read_json(str(joint_path), "joint JSON")
        parse_joint(joint)
        reading = unit_conversion.read_in(obj.get("units"), joint["units"], source="the sweep description",
                                          field="units", used_by="the joint file's units")
        if reading.converts:
            joint = unit_conversion.joint_dict(joint, reading.units)
        table, loads_reading = read_loads(loads_path, reading.units, used_by="the sweep's units")
    except ReferenceInputError as exc:
        raise InputError("joint/loads", "a valid joint and loads file", str(exc)) from None
    notices = tuple(r.notice for r in (reading, loads_reading) if r.notice)
    return joint_path, joint, table, notices


def _solver(solver: Any, joint: dict) -> tuple[str, str, str, dict]:
    """The ``solver`` table: kind, formulation, facet mode and the physics options the joint accepts."""
    _check_keys(solver, "solver", "solver")
    kind = solver.get("kind", "reference")
    if kind not in SOLVERS:
        raise InputError("solver.kind", f"one of {tuple(SOLVERS)}", kind)
    formulation = solver.get("formulation", SOLVERS[kind][0])
    if formulation not in SOLVERS[kind]:
        raise InputError("solver.formulation", f"one of {SOLVERS[kind]} for solver {kind!r}", formulation)
    facet = solver.get("facet", "equality")
    if facet not in ("equality", "contact"):
        raise InputError("solver.facet", "'equality' or 'contact'", facet)
    options = solver.get("options", {})
    if not isinstance(options, dict) or set(options) - set(PHYSICS):
        raise InputError("solver.options", f"a table with keys among {sorted(PHYSICS)}", options)
    try:
        parse_joint(with_physics(joint, options))
    except ReferenceInputError as exc:
        raise InputError("solver.options", f"physics options the joint accepts ({exc})", options) from None
    return kind, formulation, facet, options


def _stepping(solver: dict, kind: str, formulation: str, loads: np.ndarray) -> tuple[float | None, str | None]:
    """``solver.timestep`` and ``solver.integrator``: an engine-dynamic sweep's MuJoCo stepping (defaults:
    :data:`DYNAMIC_TIMESTEP`, Euler; at least :data:`MIN_TIMESTEP`); (None, None) for the other formulations,
    which refuse the keys."""
    dynamic = kind == "engine" and formulation == "dynamic"
    for key in ("timestep", "integrator"):
        if key in solver and not dynamic:
            raise InputError(f"solver.{key}", "no such key except with kind 'engine' and formulation 'dynamic'",
                             solver[key])
    if not dynamic:
        return None, None
    smallest = MIN_TIMESTEP
    shortest = float(np.min(np.diff(loads[:, 0]))) if len(loads) > 1 else DYNAMIC_TIMESTEP
    timestep = solver.get("timestep", DYNAMIC_TIMESTEP)
    if isinstance(timestep, bool) or not isinstance(timestep, (int, float)) or not \
            smallest <= timestep <= max(shortest, smallest):
        raise InputError("solver.timestep", f"a time step in seconds from {smallest:g} to the load table's shortest "
                         f"interval {shortest:g}", timestep)
    integrator = solver.get("integrator", DYNAMIC_INTEGRATORS[0])
    if integrator not in DYNAMIC_INTEGRATORS:
        raise InputError("solver.integrator", f"one of {DYNAMIC_INTEGRATORS}", integrator)
    return float(timestep), integrator


def _combine(combine: Any) -> tuple[str, int | None, int | None]:
    """The ``combine`` table: the rule, and the samples and seed of a Latin hypercube."""
    _check_keys(combine, "combine", "combine")
    rule = combine.get("rule", "grid")
    if rule not in RULES:
        raise InputError("combine.rule", f"one of {RULES}", rule)
    samples, seed = combine.get("samples"), combine.get("seed")
    if rule == "latin_hypercube":
        for key, value, lo in (("samples", samples, 1), ("seed", seed, 0)):
            if isinstance(value, bool) or not isinstance(value, int) or value < lo:
                raise InputError(f"combine.{key}", f"a whole number >= {lo} (latin_hypercube)", value)
    elif samples is not None or seed is not None:
        raise InputError("combine.samples", "no samples/seed except with rule 'latin_hypercube'", samples)
    return rule, samples, seed


def _parameters(raw: Any, base_joint: dict, rule: str) -> tuple[Parameter, ...]:
    """The ``parameters`` list: unique names; distributions only for a Latin hypercube."""
    if not isinstance(raw, list) or not raw:
        raise InputError("parameters", "a non-empty list of parameters", raw)
    parameters = tuple(_parameter(p, i, base_joint) for i, p in enumerate(raw))
    names = [p.name for p in parameters]
    if len(set(names)) != len(names):
        raise InputError("parameters[].name", "unique parameter names", names)
    for i, p in enumerate(parameters):
        if p.distribution is not None and rule != "latin_hypercube":
            raise InputError(f"parameters[{i}].distribution", "values or a range (a distribution needs rule "
                             "'latin_hypercube')", p.distribution)
    return parameters


def _outputs(outputs: Any) -> tuple[list[str], list[str]]:
    """The ``outputs`` table: summary quantities and the result columns kept as histories."""
    _check_keys(outputs, "outputs", "outputs")
    summary = outputs.get("summary", list(DEFAULT_OUTPUTS))
    if not isinstance(summary, list) or not summary or any(s not in OUTPUTS for s in summary):
        raise InputError("outputs.summary", f"a non-empty list of names among {sorted(OUTPUTS)}", summary)
    histories = outputs.get("histories", [])
    if not isinstance(histories, list):
        raise InputError("outputs.histories", "a list of result-column names", histories)
    for h in histories:
        check_history_name(h, "outputs.histories")
    return summary, histories


def _sensitivity(obj: Mapping[str, Any]) -> float | None:
    """The ``sensitivity`` table's relative finite-difference step, if any."""
    if "sensitivity" not in obj:
        return None
    _check_keys(obj["sensitivity"], "sensitivity", "sensitivity")
    step = finite_number(obj["sensitivity"].get("step"), "sensitivity.step")
    if not 0.0 < step < 0.5:
        raise InputError("sensitivity.step", "a relative step between 0 and 0.5", step)
    return step


def _chunk_size(run: Any, formulation: str) -> int:
    """The ``run`` table's cases per chunk (250 for the batch formulation, else 4)."""
    _check_keys(run, "run", "run")
    chunk = run.get("chunk_size", 250 if formulation == "batch" else 4)
    if isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1:
        raise InputError("run.chunk_size", "a whole number >= 1", chunk)
    return chunk


def _check_case_values(spec: SweepSpec, raw: list) -> None:
    """Every value a case will use: numbers where the base is one, within bounds, accepted by the joint."""
    for i, (p, rawp) in enumerate(zip(spec.parameters, raw, strict=True)):
        used = [c.values[p.name] for c in spec.cases]
        where = f"parameters[{i}]"
        if p.numeric:
            bad = [v for v in used if isinstance(v, bool) or not isinstance(v, (int, float))]
            if bad:  # the value as the user wrote it, not the design's expanded list
                raise InputError(f"{where}.values", "numbers only (the base value is a number)", bad[0])
            _bounds(rawp, p, used, where)
            checks = sorted({min(used), max(used)})
        else:
            checks = list(dict.fromkeys(used))
        for value in checks:
            _check_value(spec, p, value, f"{where}.values")


def load_spec(path: str | Path) -> SweepSpec:
    """Read and validate a sweep description: ``.toml`` (tomllib) or ``.json``.

    Raises
    ------
    InputError
        If the file cannot be read or parsed, or for the first problem in it (the message
        names the file and the field).
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
        obj = tomllib.loads(text) if path.suffix.lower() == ".toml" else json.loads(text)
    except OSError as exc:
        raise InputError("(file)", f"a readable sweep description ({path})", exc.strerror) from None
    except UnicodeDecodeError:
        raise InputError("(file)", f"a sweep description in UTF-8 text ({path})", "not UTF-8 text") from None
    except (tomllib.TOMLDecodeError, json.JSONDecodeError) as exc:
        raise InputError("(file)", f"valid {'TOML' if path.suffix.lower() == '.toml' else 'JSON'} ({path})",
                         str(exc)) from None
    try:
        return parse_spec(obj, path.parent)
    except InputError as exc:
        raise InputError(f"{path.name}: {exc.field}", exc.allowed, exc.got) from None
