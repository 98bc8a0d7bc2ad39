"""An impact sweep's description (``eddy-impact-sweep/1``, TOML or JSON; docs/SWEEP.md "Impact sweeps") and its cases.

A sweep varies the T1 pulse and the head–neck description of :func:`mjjoint.impact.run.run_impact` runs::

    schema = "eddy-impact-sweep/1"
    pulse = "pulse.csv"          # optional: the shipped NBDL 15 g mean pulse
    integrator = "RK4"           # RK4 (default) | Euler | implicitfast
    timestep = 1e-5              # [s]
    duration = 0.3               # optional [s]: stop every case there (default: each case's pulse end)
    combine = "grid"             # grid: every combination (default) | zip: the i-th values together
    facet = "equality"           # equality: bilateral facets (default, the paper's) | contact: unilateral
    chunk_size = 8               # optional: cases per unit of work and part file (default DEFAULT_CHUNK_SIZE)

    [[parameter]]
    name = "pulse.amplitude"     # × the pulse's ax, az and theta (the whole base motion scaled)
    values = [0.8, 1.0, 1.2]     # or range = {start, stop, num} (or step): mjjoint.sweep.parameters

    [[parameter]]
    name = "pulse.time_scale"    # × the pulse's times (the same accelerations over a longer or shorter pulse)
    values = [1.0, 1.5]

    [[parameter]]
    name = "tissue.elastic_scale"  # × A1..A4 (Eq 2.1's elastic polynomial) of the elements, every level
    elements = ["anterior_longitudinal_ligament"]   # optional: only these elements
    values = [0.5, 1.0]

    [[parameter]]
    name = "upper_neck.damping"  # the C0–C2 hinge's damping [N·m·s/rad] (a value, not a factor)
    values = [0.0, 0.5]

The other kinds: ``tissue.damping_scale`` (× A5, Eq 2.1's velocity constant) and ``upper_neck.stiffness_scale``
(× the moments of the C0–C2 curve's points: a stiffer or softer hinge at the same rotations). File paths in the
description are relative to it. The parameters' values and the combine rules are every sweep's
(:mod:`mjjoint.sweep.parameters`, :mod:`mjjoint.sweep.combine`); the cases run as
:mod:`mjjoint.sweep.impact_run` runs them.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import tomllib

from mjjoint.errors import InputError
from mjjoint.impact.pulse import Pulse, read_pulse
from mjjoint.impact.report import NBDL_PULSE
from mjjoint.impact.run import DEFAULT_TIMESTEP
from mjjoint.resources import data_path
from mjjoint.scene.facets import FACET_MODES
from mjjoint.scene.head_neck import TWO_JOINTS
from mjjoint.scene.load import check_not_a_description
from mjjoint.sweep.combine import Case, cases
from mjjoint.sweep.parameters import Parameter, finite_number, parse_values

__all__ = ["DEFAULT_CHUNK_SIZE", "KINDS", "SCHEMA", "ImpactSweepSpec", "case_description", "case_pulse",
           "load_impact_sweep", "parse_impact_sweep"]

SCHEMA = "eddy-impact-sweep/1"
KINDS = ("pulse.amplitude", "pulse.time_scale", "tissue.elastic_scale", "tissue.damping_scale",
         "upper_neck.stiffness_scale", "upper_neck.damping")
"""The parameters an impact sweep varies (module docstring); all but ``upper_neck.damping`` are scale factors."""

TOP_KEYS = ("schema", "description", "pulse", "integrator", "timestep", "duration", "combine", "threads",
            "facet", "chunk_size", "parameter")
PARAMETER_KEYS = ("name", "values", "range", "elements")
RULES = ("grid", "zip")
"""The combine rules of an impact sweep (:mod:`mjjoint.sweep.combine`; the others need a base case)."""
INTEGRATORS = ("RK4", "Euler", "implicitfast")
DEFAULT_CHUNK_SIZE = 4
"""Cases per unit of work and part file where the description gives no ``chunk_size``: the chunks are what the worker
processes share out (:func:`mjjoint.sweep.impact_run.run_impact_sweep`), so a sweep of many cases keeps every core
busy, and an interruption loses at most a chunk."""


@dataclass(frozen=True)
class ImpactSweepSpec:
    """A validated impact sweep (module docstring)."""

    source: str
    pulse_path: Path
    pulse: Pulse
    integrator: str
    timestep: float
    duration: float | None
    combine: str
    threads: int | None
    parameters: tuple[Parameter, ...]
    cases: tuple[Case, ...]
    facet: str = "equality"
    """Every case's facet mode (:data:`mjjoint.scene.facets.FACET_MODES`)."""
    chunk_size: int | None = None
    """Cases per unit of work and part file (None: :data:`DEFAULT_CHUNK_SIZE`)."""

    def as_dict(self) -> dict[str, Any]:
        """What the results file records of the sweep (its metadata)."""
        return {"schema": SCHEMA, "source": self.source, "pulse": str(self.pulse_path), "integrator": self.integrator,
                "timestep": self.timestep, "duration": self.duration, "combine": self.combine, "facet": self.facet,
                "parameters": [{"name": p.name, "values": list(p.values),
                                "elements": list(p.elements) if p.elements else None} for p in self.parameters],
                **({"chunk_size": self.chunk_size} if self.chunk_size is not None else {})}


def _number(value: Any, where: str, source: str, *, positive: bool = False) -> float:
    number = finite_number(value, where, source)
    if positive and not number > 0:
        raise InputError(where, "a positive number", value, source=source)
    return number


def _parameter(raw: Any, i: int, source: str) -> Parameter:
    where = f"parameter[{i}]"
    if not isinstance(raw, Mapping):
        raise InputError(where, "a table with name and values", raw, source=source)
    unknown = sorted(set(raw) - set(PARAMETER_KEYS))
    if unknown:
        raise InputError(f"{where}.{unknown[0]}", f"one of {PARAMETER_KEYS}", unknown[0], source=source)
    name = raw.get("name")
    if name not in KINDS:
        raise InputError(f"{where}.name", f"one of {KINDS}", name, source=source)
    values, _ = parse_values(raw, where, source, distributions=False)
    scale = name != "upper_neck.damping"
    vals = tuple(_number(v, f"{where}.values", source, positive=scale) for v in values)
    if not scale and min(vals) < 0:
        raise InputError(f"{where}.values", "dampings >= 0 [N m s/rad]", min(vals), source=source)
    elements = raw.get("elements")
    if elements is not None:
        if not name.startswith("tissue.") or not (isinstance(elements, list) and elements
                                                  and all(isinstance(e, str) for e in elements)):
            raise InputError(f"{where}.elements", "a list of element names, for tissue.* parameters only",
                             elements, source=source)
        elements = tuple(elements)
    return Parameter(name=name, values=vals, elements=elements)


def parse_impact_sweep(obj: Any, base_dir: str | Path = ".", source: str = "(sweep)") -> ImpactSweepSpec:
    """Validate an impact sweep description (module docstring).

    Raises
    ------
    InputError
        Naming the file and the field: unknown keys, a wrong schema, a bad integrator, time step or duration, a
        parameter not among :data:`KINDS`, non-positive scale factors, unequal lengths under ``zip``, a chunk size
        below 1, a facet mode not among :data:`mjjoint.scene.facets.FACET_MODES`, a pulse that cannot be read.
    """
    if not isinstance(obj, Mapping):
        raise InputError("(file)", "a table of sweep settings", type(obj).__name__, source=source)
    check_not_a_description(obj, "an impact sweep description", SCHEMA, 'docs/SWEEP.md "Impact sweeps"', source)
    unknown = sorted(set(obj) - set(TOP_KEYS))
    if unknown:
        raise InputError(unknown[0], f"one of {TOP_KEYS}", unknown[0], source=source)
    if obj.get("schema") != SCHEMA:
        raise InputError("schema", repr(SCHEMA), obj.get("schema"), source=source)
    base = Path(base_dir)
    pulse_path = base / obj["pulse"] if "pulse" in obj else data_path(NBDL_PULSE)
    integrator = obj.get("integrator", "RK4")
    if integrator not in INTEGRATORS:
        raise InputError("integrator", f"one of {INTEGRATORS}", integrator, source=source)
    timestep = _number(obj.get("timestep", DEFAULT_TIMESTEP), "timestep", source, positive=True)
    duration = _number(obj["duration"], "duration", source, positive=True) if "duration" in obj else None
    combine = obj.get("combine", "grid")
    if combine not in RULES:
        raise InputError("combine", "'grid' or 'zip'", combine, source=source)
    facet = obj.get("facet", "equality")
    if facet not in FACET_MODES:
        raise InputError("facet", f"one of {FACET_MODES}", facet, source=source)
    threads, chunk_size = obj.get("threads"), obj.get("chunk_size")
    for key, value in (("threads", threads), ("chunk_size", chunk_size)):
        if value is not None and not (isinstance(value, int) and not isinstance(value, bool) and value >= 1):
            raise InputError(key, "a whole number >= 1", value, source=source)
    raw = obj.get("parameter", [])
    if not isinstance(raw, list) or not raw:
        raise InputError("parameter", "at least one [[parameter]] table", raw, source=source)
    parameters = tuple(_parameter(p, i, source) for i, p in enumerate(raw))
    names = [p.name for p in parameters]
    if len(set(names)) != len(names):
        raise InputError("parameter", "each parameter once", names, source=source)
    return ImpactSweepSpec(source, pulse_path, read_pulse(pulse_path), integrator, timestep, duration, combine,
                           threads, parameters, tuple(cases(parameters, combine, source=source)), facet, chunk_size)


def load_impact_sweep(path: str | Path) -> ImpactSweepSpec:
    """Read and validate an impact sweep file (``.toml`` or ``.json``)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError("(file)", "a readable impact sweep description", exc.strerror, source=str(path)) from None
    try:
        obj = tomllib.loads(text) if path.suffix.lower() == ".toml" else json.loads(text)
    except (tomllib.TOMLDecodeError, json.JSONDecodeError) as exc:
        raise InputError("(file)", "valid TOML or JSON", str(exc), source=str(path)) from None
    return parse_impact_sweep(obj, path.parent, str(path))


def case_pulse(spec: ImpactSweepSpec, case: Case) -> Pulse:
    """The case's pulse: the sweep's with its amplitude and time scale."""
    p, v = spec.pulse, case.values
    a, s = v.get("pulse.amplitude", 1.0), v.get("pulse.time_scale", 1.0)
    return replace(p, t=p.t * s, ax=p.ax * a, az=p.az * a, theta=p.theta * a)


def _scale_constants(description: dict, parameter: Parameter, factor: float) -> dict:
    """A copy of the description with the chosen constants of the chosen elements (every level) × ``factor``."""
    indices = range(4) if parameter.name == "tissue.elastic_scale" else (4,)
    out = dict(description)
    out["levels"] = []
    found = set()
    for level in description["levels"]:
        level = dict(level)
        elements = []
        for element in level["elements"]:
            if parameter.elements is None or element["name"] in parameter.elements:
                found.add(element["name"])
                constants = list(element["constants"])
                for i in indices:
                    constants[i] = constants[i] * factor
                element = {**element, "constants": constants}
            elements.append(element)
        level["elements"] = elements
        out["levels"].append(level)
    missing = sorted(set(parameter.elements or ()) - found)
    if missing:
        raise InputError(f"{parameter.name}.elements", "names of the description's elements", missing)
    return out


def _law_case(law: Mapping[str, Any], name: str, value: float) -> dict[str, Any]:
    """An upper-neck hinge law object with ``upper_neck.damping`` set or ``upper_neck.stiffness_scale`` applied
    (its moments × value)."""
    out = dict(law)
    if name == "upper_neck.damping":
        out["damping_Nms_per_rad"] = value
    else:
        for key in ("flexion_deg_at_Nm", "extension_deg_at_Nm"):
            out[key] = [[moment * value, angle] for moment, angle in out[key]]
    return out


def case_description(description: Mapping[str, Any], spec: ImpactSweepSpec, case: Case) -> dict:
    """The head–neck chain description of a case: the base description with its tissue parameters set."""
    out = dict(description)
    for p in spec.parameters:
        value = case.values[p.name]
        if p.name in ("tissue.elastic_scale", "tissue.damping_scale"):
            out = _scale_constants(out, p, value)
        elif p.name.startswith("upper_neck."):
            un = dict(out["head"]["upper_neck"])
            if un.get("model") == TWO_JOINTS:  # each joint's law alike
                un.update({j: _law_case(un[j], p.name, value) for j in ("C0C1", "C1C2")})
            else:
                un = _law_case(un, p.name, value)
            out["head"] = {**out["head"], "upper_neck": un}
    return out
