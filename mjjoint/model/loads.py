"""Load histories for the engine: read a loads CSV (a joint's or a chain's) into the scene's unit system.

The engine's scenes are SI; the shipped histories are in the paper's lb-in-s and say so
(``# units: lb-in-s``). Every reader here follows the one units rule,
:func:`mjjoint.units.read_in`: a history that states its units is converted to the units of
what it is used with; one that states none is read in those units. Either way the
:class:`~mjjoint.units.Reading` returned carries the notice the caller prints.
"""

from __future__ import annotations

import re
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from mjjoint import units as unit_conversion
from mjjoint.errors import InputError
from mjjoint.law.tissue import StaticForceError
from mjjoint.resources import LOADS_RAMP, data_path
from mjjoint_reference import load_loads
from mjjoint_reference.chain.chain_description import parse_chain
from mjjoint_reference.chain.chain_loads import load_chain_loads
from mjjoint_reference.formats.io import data_lines, read_csv_table


def read_loads(path: str | Path | None, to_units: str = unit_conversion.SI, *,
               used_by: str = "the scene's units") -> tuple[np.ndarray, unit_conversion.Reading]:
    """The history as a table ``t, F13, F23, M3`` of shape (m, 4) in ``to_units``.

    Parameters
    ----------
    path : path-like or None
        Loads CSV (MODEL.md §11); None: the shipped ramp.
    to_units : str
        Unit system of what the loads are used with (a scene's SI, a joint file's units).
    used_by : str
        What that is, for the notice.

    Returns
    -------
    table : ndarray, shape (m, 4)
        In ``to_units``.
    reading : Reading
        The units the file is in and the notice (:func:`mjjoint.units.read_in`).

    Raises
    ------
    mjjoint_reference.InputError
        For a malformed file (names the file, the field and what is allowed).
    """
    source = data_path(LOADS_RAMP) if path is None else Path(path)
    loads = load_loads(source)
    reading = unit_conversion.read_in(loads.units, to_units, source=str(source), used_by=used_by)
    table = np.column_stack([loads.t, loads.F13, loads.F23, loads.M3])
    _check_start(table[:, 0], source)
    if reading.converts:
        table = unit_conversion.loads(table, reading.units, to_units)
    return table, reading


def read_chain_loads(path: str | Path | None, chain: dict[str, Any], *, model_units: str = unit_conversion.SI,
                     used_by: str = "the scene's units") -> tuple[np.ndarray, unit_conversion.Reading]:
    """A chain's history as a table ``t`` and (F13, F23, M3) per moving vertebra, bottom-up, in SI.

    Parameters
    ----------
    path : path-like or None
        Chain loads CSV (docs/CHAIN.md §3; a single joint's loads CSV loads the top
        vertebra); None: the shipped ramp at the top vertebra.
    chain : dict
        The chain description (only its vertebrae's names are used).
    model_units : str
        Units of what the loads are used with: a file that states none is read in them.
    used_by : str
        What that is, for the notice.

    Returns
    -------
    table : ndarray, shape (m, 1 + 3 n)
        In SI, whatever the file's units.
    reading : Reading
        The units the file is in and the notice (:func:`mjjoint.units.read_in`).

    Raises
    ------
    mjjoint_reference.InputError
        For a malformed file or a column naming no moving vertebra.
    """
    source = data_path(LOADS_RAMP) if path is None else Path(path)
    _, _, stated = read_csv_table(str(source), "chain loads CSV", lambda header: None)
    reading = unit_conversion.read_in(stated, model_units, source=str(source), used_by=used_by)
    loads = load_chain_loads(source, replace(parse_chain(chain), units=reading.units))
    table = np.column_stack([loads.t, loads.values.reshape(len(loads), -1)])
    _check_start(table[:, 0], source)
    for k in range(loads.values.shape[1]):
        cols = [0, 1 + 3 * k, 2 + 3 * k, 3 + 3 * k]
        table[:, cols[1:]] = unit_conversion.loads(table[:, cols], reading.units, unit_conversion.SI)[:, 1:]
    return table, reading


def row0_error(source: str | Path | None, reading: unit_conversion.Reading, row: Any, why: str) -> InputError:
    """The error of a loads file whose row 0 the joint cannot carry in its section 5.1 state.

    It names the file, row 0 with its loads and the units they were read in (the cause is the loads, not the
    element whose law they overload, which ``why`` names).

    Parameters
    ----------
    source : path-like or None
        The loads file (None: the shipped ramp).
    reading : Reading
        How the file was read (:func:`mjjoint.units.read_in`).
    row : sequence of 4 floats
        Row 0 as read: ``t, F13, F23, M3`` in ``reading.units``.
    why : str
        What went wrong (the element, the force it would need, what its law carries).
    """
    t, f13, f23, m3 = (float(v) for v in row)
    force, moment = ("lb", "in lb") if reading.units == unit_conversion.US else ("N", "N m")
    how = "as stated" if reading.stated else "the default: the file states no units"
    got = (f"t = {t:g} s, F13 = {f13:.6g} {force}, F23 = {f23:.6g} {force}, M3 = {m3:.6g} {moment} "
           f"(read in {reading.units}, {how})")
    path = data_path(LOADS_RAMP) if source is None else source
    return InputError(f"row 0 (line {data_lines(path)[0]})", f"loads the joint can carry in its section 5.1 state "
                      f"({why})", _Shown(got), str(path))


def static_force_reason(exc: Any) -> str:
    """``why`` of :func:`row0_error` for a :class:`~mjjoint.law.tissue.StaticForceError` or the reference's error."""
    if isinstance(exc, StaticForceError):
        name = re.fullmatch(r"(?:.*\.)?elements\[(.+)\]\.constants", exc.element)
        element = name.group(1) if name else exc.element
        return (f"element {element} would need a static force of {exc.force:.6g} {exc.unit}, outside the "
                f"[{exc.low:.6g}, {exc.high:.6g}] {exc.unit} its law carries on its rising branch")
    return f"element {exc.field}: {exc.allowed}, got {_plain(exc.got)}"


def _plain(value: Any) -> str:
    """A number without numpy's repr (``np.float64(...)``)."""
    try:
        return f"{float(value):.6g}"
    except (TypeError, ValueError):
        return str(value)


class _Shown(str):
    """A text shown as it is in an error (without quotes)."""

    def __repr__(self) -> str:
        return str(self)


def _check_start(t: np.ndarray, source: str | Path) -> None:
    """Raise if a history has negative times (row 0 is the static state at the start, t ≥ 0)."""
    if t.size and t[0] < 0.0:
        k = int(np.flatnonzero(t < 0.0)[-1])
        raise InputError(f"t (line {data_lines(source)[k]})",
                         "times >= 0 s (the first row is the section 5.1 state at the start of the history)",
                         float(t[k]), str(source))
