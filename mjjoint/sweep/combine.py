"""How a sweep's parameters combine into cases, the same for every kind of sweep.

Rules (``combine.rule`` of a joint sweep, ``combine`` of an impact sweep):

* ``grid``: every combination of the parameters' values (:func:`itertools.product`);
* ``zip``: the i-th values of every parameter together (equal numbers of values);
* ``one_at_a_time``: the base case, then each parameter's other values with the rest at base;
* ``latin_hypercube``: ``samples`` points of :class:`scipy.stats.qmc.LatinHypercube` (``seed``), mapped through
  each parameter's list or distribution.

With a sensitivity step ``h`` the base case and ``base·(1 ± h)`` of every numeric parameter are added
(:func:`cases`), the finite-difference neighbours of ``mjjoint sweep-report``.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

from scipy.stats import qmc

from mjjoint.errors import InputError
from mjjoint.sweep.parameters import Parameter

__all__ = ["RULES", "Case", "cases", "design"]

RULES = ("grid", "zip", "one_at_a_time", "latin_hypercube")


@dataclass(frozen=True)
class Case:
    """One case: its id, its role in the design and the value of every parameter.

    ``role`` is ``"design"``, ``"base"`` or ``"fd+"``/``"fd-"`` (a finite-difference
    neighbour of the base case in parameter ``fd_parameter``).
    """

    case_id: int
    role: str
    fd_parameter: str
    values: dict


def design(parameters: tuple[Parameter, ...], rule: str, samples: int | None = None, seed: int | None = None, *,
           where: str = "combine", source: str | None = None) -> list[dict]:
    """The value of every parameter in each designed case, in case order (module docstring).

    Raises
    ------
    InputError
        Naming ``where``: parameters of unequal lengths under ``zip``.
    """
    names = [p.name for p in parameters]
    if rule == "grid":
        return [dict(zip(names, combo, strict=True)) for combo in itertools.product(*(p.values for p in parameters))]
    if rule == "zip":
        if len({len(p.values) for p in parameters}) > 1:
            raise InputError(where, "parameters with the same number of values for 'zip'",
                             {p.name: len(p.values) for p in parameters}, source=source)
        return [dict(zip(names, row, strict=True)) for row in zip(*(p.values for p in parameters), strict=True)]
    base = {p.name: p.base for p in parameters}
    if rule == "one_at_a_time":
        out = [dict(base)]
        for p in parameters:
            out += [base | {p.name: v} for v in p.values if v != p.base]
        return out
    u = qmc.LatinHypercube(d=len(parameters), rng=seed).random(samples)
    columns = [p.from_unit(u[:, k]) for k, p in enumerate(parameters)]
    return [dict(zip(names, row, strict=True)) for row in zip(*columns, strict=True)]


def cases(parameters: tuple[Parameter, ...], rule: str, samples: int | None = None, seed: int | None = None,
          step: float | None = None, *, where: str = "combine", source: str | None = None) -> list[Case]:
    """The design's cases, then (with a sensitivity ``step``) the base case and ± steps of every numeric parameter."""
    out = [Case(i, "base" if rule == "one_at_a_time" and i == 0 else "design", "", values)
           for i, values in enumerate(design(parameters, rule, samples, seed, where=where, source=source))]
    if step is not None:
        base = {p.name: p.base for p in parameters}
        if rule != "one_at_a_time":
            out.append(Case(len(out), "base", "", dict(base)))
        for p in (p for p in parameters if p.numeric):
            h = step * abs(p.base) if p.base != 0 else step
            for role, sign in (("fd-", -1.0), ("fd+", 1.0)):
                out.append(Case(len(out), role, p.name, base | {p.name: float(p.base + sign * h)}))
    return out
