"""Load histories for the engine: read a loads CSV (a joint's or a chain's) into the scene's unit system.

The engine's scenes are SI; the shipped histories are in the paper's lb-in-s and say so
(``# units: lb-in-s``). Every reader here follows the one units rule,
:func:`mjjoint.units.read_in`: a history that states its units is converted to the units of
what it is used with; one that states none is read in those units. Either way the
:class:`~mjjoint.units.Reading` returned carries the notice the caller prints.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from mjjoint import units as unit_conversion
from mjjoint.resources import LOADS_RAMP, data_path
from mjjoint_reference import load_loads
from mjjoint_reference.chain_description import parse_chain
from mjjoint_reference.chain_loads import load_chain_loads
from mjjoint_reference.io import read_csv_table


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
    for k in range(loads.values.shape[1]):
        cols = [0, 1 + 3 * k, 2 + 3 * k, 3 + 3 * k]
        table[:, cols[1:]] = unit_conversion.loads(table[:, cols], reading.units, unit_conversion.SI)[:, 1:]
    return table, reading
