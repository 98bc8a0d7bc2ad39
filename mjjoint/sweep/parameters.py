"""Swept parameters: one quantity's name, what it changes and the values it takes, for every kind of sweep.

A parameter's values come from exactly one of three keys, whichever kind of case it varies (a joint sweep,
:mod:`mjjoint.sweep.spec`; an impact sweep, :mod:`mjjoint.sweep.impact_spec`)::

    values = [-15, -22, -35]                       # a list
    range = {start = 0.5, stop = 1.5, num = 5}     # or {start, stop, step}
    distribution = {kind = "uniform", low, high}   # or {kind = "normal", mean, sd}: Latin hypercube only

What a parameter changes (a path, an operation, the impact kinds' named scalings) is its kind's;
:class:`Parameter` carries it, and :mod:`mjjoint.sweep.combine` makes cases of the values.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.stats import norm

from mjjoint.errors import InputError

__all__ = ["VALUE_KEYS", "Parameter", "finite_number", "parse_values"]

VALUE_KEYS = ("values", "range", "distribution")


@dataclass(frozen=True, kw_only=True)
class Parameter:
    """One swept quantity.

    Attributes
    ----------
    name : str
        Column name in the results (``param.NAME``); for an impact sweep also its kind.
    values : tuple or None
        The values of a list or range (None for a distribution).
    distribution : dict or None
        ``{"kind": "uniform", "low", "high"}`` or ``{"kind": "normal", "mean", "sd"}``.
    base : object
        The base-case value (None where the kind has no base case).
    path, op : str or None
        A joint sweep's change: a path into the joint description or a named operation.
    elements : tuple of str or None
        An impact sweep's tissue scaling: only these elements (None: all).
    """

    name: str
    values: tuple | None
    distribution: dict | None = None
    base: Any = None
    path: str | None = None
    op: str | None = None
    elements: tuple[str, ...] | None = None

    @property
    def numeric(self) -> bool:
        """Whether the values are numbers (not flags or labels)."""
        return isinstance(self.base, (int, float)) and not isinstance(self.base, bool)

    def from_unit(self, u: np.ndarray) -> list:
        """Values for Latin-hypercube coordinates ``u`` in [0, 1)."""
        if self.values is not None:
            return [self.values[min(int(x * len(self.values)), len(self.values) - 1)] for x in u]
        d = self.distribution
        if d["kind"] == "uniform":
            return [float(v) for v in d["low"] + u * (d["high"] - d["low"])]
        return [float(v) for v in norm.ppf(u, loc=d["mean"], scale=d["sd"])]


def finite_number(value: Any, where: str, source: str | None = None) -> float:
    """``value`` as a float; an :class:`InputError` naming ``where`` unless it is a finite number."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InputError(where, "a finite number", value, source=source)
    return float(value)


def parse_values(spec: dict, where: str, source: str | None = None, *,
                 distributions: bool = True) -> tuple[tuple | None, dict | None]:
    """A parameter table's values: ``(values, None)`` for a list or range, ``(None, distribution)``.

    Raises
    ------
    InputError
        Naming ``where`` and the key: not exactly one of :data:`VALUE_KEYS` (``distribution`` only where
        ``distributions``), an empty list or range, a range that does not go from start towards stop, a bad
        distribution.
    """
    keys = VALUE_KEYS if distributions else VALUE_KEYS[:2]
    given = [k for k in VALUE_KEYS if k in spec]
    if len(given) != 1 or given[0] not in keys:
        raise InputError(where, f"exactly one of {', '.join(repr(k) for k in keys)}", given, source=source)
    if "values" in spec:
        values = spec["values"]
        if not isinstance(values, list) or not values:
            raise InputError(f"{where}.values", "a non-empty list of values", values, source=source)
        return tuple(values), None
    if "range" in spec:
        return _range(spec["range"], f"{where}.range", source), None
    return None, _distribution(spec["distribution"], f"{where}.distribution", source)


def _range(r: Any, where: str, source: str | None) -> tuple[float, ...]:
    if not isinstance(r, dict) or set(r) - {"start", "stop", "num", "step"} or ("num" in r) == ("step" in r):
        raise InputError(where, "{start, stop, num} or {start, stop, step}", r, source=source)
    start = finite_number(r.get("start"), f"{where}.start", source)
    stop = finite_number(r.get("stop"), f"{where}.stop", source)
    if "num" in r:
        num = r["num"]
        if isinstance(num, bool) or not isinstance(num, int) or num < 1:
            raise InputError(f"{where}.num", "a whole number >= 1 (an empty grid runs nothing)", num, source=source)
        return tuple(float(v) for v in np.linspace(start, stop, num))
    step = finite_number(r["step"], f"{where}.step", source)
    count = math.floor((stop - start) / step + 1e-9) + 1 if step != 0.0 else 0
    if count < 1:
        raise InputError(where, "a step that goes from start towards stop (the grid is empty)", r, source=source)
    return tuple(float(start + i * step) for i in range(count))


def _distribution(d: Any, where: str, source: str | None) -> dict:
    if not isinstance(d, dict) or d.get("kind") not in ("uniform", "normal"):
        raise InputError(where, "{kind = 'uniform', low, high} or {kind = 'normal', mean, sd}", d, source=source)
    keys = ("low", "high") if d["kind"] == "uniform" else ("mean", "sd")
    if set(d) != {"kind", *keys}:
        raise InputError(where, f"the keys kind, {', '.join(keys)}", d, source=source)
    out = {"kind": d["kind"], **{k: finite_number(d[k], f"{where}.{k}", source) for k in keys}}
    if (d["kind"] == "uniform" and not out["low"] < out["high"]) or (d["kind"] == "normal" and out["sd"] <= 0):
        raise InputError(where, "low < high (uniform) or sd > 0 (normal)", d, source=source)
    return out
