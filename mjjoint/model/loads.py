"""Load histories for the engine: read a loads CSV (a joint's or a chain's) into the scene's unit system.

The engine's scenes are SI; the shipped histories are in the paper's lb-in-s and say so
(``# units: lb-in-s``). A history that states its units is converted through
:mod:`mjjoint.units` (and the caller reports the conversion); one that states none is
taken to be in the scene's units.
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


def read_loads(path: str | Path | None, to_units: str = unit_conversion.SI) -> tuple[np.ndarray, str]:
    """The history as a table ``t, F13, F23, M3`` of shape (m, 4) in ``to_units``.

    Parameters
    ----------
    path : path-like or None
        Loads CSV (MODEL.md §11); None: the shipped ramp.
    to_units : str
        Unit system of the scene.

    Returns
    -------
    table : ndarray, shape (m, 4)
    stated : str
        The units the file is in (its ``# units:`` comment, else ``to_units``).

    Raises
    ------
    mjjoint_reference.InputError
        For a malformed file (names the file, the field and what is allowed).
    """
    source = data_path(LOADS_RAMP) if path is None else Path(path)
    loads = load_loads(source)
    stated = loads.units or to_units
    table = np.column_stack([loads.t, loads.F13, loads.F23, loads.M3])
    if stated != to_units:
        table = unit_conversion.loads(table, unit_conversion.check_units(stated, f"{source}: # units"), to_units)
    return table, stated


def read_chain_loads(path: str | Path | None, chain: dict[str, Any]) -> tuple[np.ndarray, str]:
    """A chain's history as a table ``t`` and (F13, F23, M3) per moving vertebra, bottom-up, in SI.

    Parameters
    ----------
    path : path-like or None
        Chain loads CSV (docs/CHAIN.md §3; a single joint's loads CSV loads the top
        vertebra); None: the shipped ramp at the top vertebra.
    chain : dict
        The chain description in SI (:func:`mjjoint.scene.export.export_chain`).

    Returns
    -------
    table : ndarray, shape (m, 1 + 3 n)
    stated : str
        The units the file is in (its ``# units:`` comment, else SI).

    Raises
    ------
    mjjoint_reference.InputError
        For a malformed file or a column naming no moving vertebra.
    """
    source = data_path(LOADS_RAMP) if path is None else Path(path)
    _, _, stated = read_csv_table(str(source), "chain loads CSV", lambda header: None)
    stated = unit_conversion.check_units(stated or unit_conversion.SI, f"{source}: # units")
    loads = load_chain_loads(source, replace(parse_chain(chain), units=stated))
    table = np.column_stack([loads.t, loads.values.reshape(len(loads), -1)])
    for k in range(loads.values.shape[1]):
        cols = [0, 1 + 3 * k, 2 + 3 * k, 3 + 3 * k]
        table[:, cols[1:]] = unit_conversion.loads(table[:, cols], stated, unit_conversion.SI)[:, 1:]
    return table, stated
