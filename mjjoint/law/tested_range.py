"""The deflections and rates on which a law's constants were fitted (Chapter III–IV)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mjjoint import units as _units


@dataclass(frozen=True)
class TestedRange:
    """Range of the test data a set of constants was fitted on (MODEL.md §5c).

    Attributes
    ----------
    x_lo, x_hi : float
        Deflection range.
    v_max : float
        Largest deflection rate tested (``inf`` where none was reported).
    units : str
        Unit system of the numbers.
    stated : bool
        False where the paper states no range and the numbers are this project's
        choice.
    source : str
        Where the numbers come from.
    """

    __test__ = False  # not a pytest test class

    x_lo: float
    x_hi: float
    v_max: float
    units: str
    stated: bool
    source: str

    def contains(self, x: ArrayLike, v: ArrayLike | None = None) -> NDArray[np.bool_]:
        """Whether ``x`` (and ``|v|``, if given) lie within the tested range."""
        x = np.asarray(x, dtype=float)
        ok = (x >= self.x_lo) & (x <= self.x_hi)
        if v is not None:
            ok = ok & (np.abs(np.asarray(v, dtype=float)) <= self.v_max)
        return ok

    def to_units(self, units: str) -> TestedRange:
        """The same range in another unit system."""
        f = _units.factor(0, 1, self.units, units)
        return dataclasses.replace(self, x_lo=self.x_lo * f, x_hi=self.x_hi * f,
                                   v_max=self.v_max * f, units=units)
