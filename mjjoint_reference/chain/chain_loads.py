"""Load histories of a chain: one CSV with a column triple per loaded vertebra (docs/CHAIN.md).

Header ``t,F13,F23,M3`` loads the top vertebra, so a single joint's loads CSV (MODEL.md
§11) drives a chain unchanged; ``C5.F13,C5.F23,C5.M3`` load the moving vertebra ``C5``
(the top vertebra may also be named so). Forces are inertial (x2, y2) components at the
vertebra's load point, the point ``c7_load_point`` of the level below it (not follower
loads, paper §2.3); M3 is a couple.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..formats.io import LOAD_COLUMNS, Loads, read_csv_table
from .chain_description import Chain

LOAD_NAMES = LOAD_COLUMNS[1:]


@dataclass(frozen=True)
class ChainLoads:
    """Loads on every moving vertebra over time.

    Attributes
    ----------
    t : ndarray, shape (m,)
        Row 0 is the static initial state.
    values : ndarray, shape (m, n, 3)
        ``(F13, F23, M3)`` on moving vertebra ``k + 1`` (the superior vertebra of level
        ``k``), zero where none is given.
    units : str or None
    """

    t: np.ndarray
    values: np.ndarray
    units: str | None = None

    def __len__(self) -> int:
        return len(self.t)

    def row(self, k: int) -> np.ndarray:
        """Loads of step ``k``, shape (n, 3)."""
        return self.values[k]

    @classmethod
    def at_top(cls, loads: Loads, chain: Chain) -> ChainLoads:
        """A single joint's load history applied to the chain's top vertebra."""
        values = np.zeros((len(loads), chain.n_levels, 3))
        values[:, -1] = np.column_stack([loads.F13, loads.F23, loads.M3])
        return cls(loads.t, values, loads.units)


def load_chain_loads(source, chain: Chain) -> ChainLoads:
    """Read a chain loads CSV (docs/CHAIN.md): ``t`` and a triple ``F13, F23, M3`` per loaded vertebra.

    Raises
    ------
    InputError
        For a column that names no moving vertebra (or the fixed one), an incomplete
        triple, a vertebra loaded twice, non-finite values, times that do not increase, or
        stated units other than the chain's.
    """
    path = str(source)
    moving = chain.vertebrae[1:]
    top = moving[-1]

    def column_of(name: str) -> tuple[int, int]:
        vertebra, _, quantity = name.rpartition(".")
        vertebra = vertebra or top
        if quantity not in LOAD_NAMES or vertebra not in moving:
            fixed = f" ('{chain.vertebrae[0]}' is fixed)" if vertebra == chain.vertebrae[0] else ""
            raise InputError("(header)", f"t and columns F13, F23, M3 or VERTEBRA.F13 ... for a moving vertebra "
                             f"of {list(moving)}{fixed}", name, path)
        return moving.index(vertebra), LOAD_NAMES.index(quantity)

    def check_header(header: list[str]) -> None:
        if header.count("t") != 1:
            raise InputError("(header)", "one column t", ",".join(header), path)
        slots = [column_of(h) for h in header if h != "t"]
        if len(set(slots)) != len(slots):
            raise InputError("(header)", "each vertebra's F13, F23, M3 once", ",".join(header), path)
        for vertebra in {v for v, _ in slots}:
            if sorted(q for v, q in slots if v == vertebra) != [0, 1, 2]:
                raise InputError("(header)", f"all three of F13, F23, M3 for vertebra '{moving[vertebra]}'",
                                 ",".join(header), path)

    header, data, units = read_csv_table(path, "chain loads CSV", check_header)
    t = data[:, header.index("t")]
    values = np.zeros((len(t), chain.n_levels, 3))
    for c, name in enumerate(header):
        if name != "t":
            values[(slice(None), *column_of(name))] = data[:, c]
    for k in range(chain.n_levels):  # the single-joint checks: finite values, increasing times
        Loads.from_arrays(t, *values[:, k].T, source=path)
    if units is not None and units != chain.units:
        raise InputError("# units", f"the chain file's units '{chain.units}'", units, path)
    return ChainLoads(t, values, units)
