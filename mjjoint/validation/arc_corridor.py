"""A law through failure judged against ARCGen corridors of the specimens' full curves (docs/VALIDATION.md §6a).

Why not the corridor at fixed deflections (:mod:`mjjoint.validation.corridor`): past the first specimen's failure,
the curves that reach a deflection are a mix of failed ones (on their post-failure decay) and intact ones (still
below their peak), so the range at a deflection near the specimens' mean failure deflection lies below the mean
failure force, which no single curve passes there. ARCGen (:mod:`mjjoint.tools.arcgen_corridor`) averages the curves
point by point along their arc length, so the characteristic average and its 1 SD corridor carry the failure peak.
The shipped corridors are ``mattucci_ligaments/corridors/<ligament>_<level>.csv`` (mm, N; written by
:mod:`mjjoint.tools.ligament_corridors`): their inner and outer lines are together the corridor's closed boundary.

A point ``(x, F)`` is **inside** where it lies in the region that boundary encloses. At a deflection ``x`` the
region's vertical section is one or more force intervals (the boundary's crossings of the vertical through ``x``,
paired in order); the interval holding ``F``, else the nearest one, is reported as the point's ``low`` and ``high``,
the characteristic average at ``x`` (on its monotone envelope) as its ``mean``. A deflection the corridor does not
reach (the boundary never crosses its vertical: the corridor does not reach the shared origin, nor the last
curve's end) is not judged.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mjjoint.errors import InputError
from mjjoint.impact.volunteers import read_table
from mjjoint.resources import data_path
from mjjoint.validation.corridor import Corridor, sample_curve

__all__ = ["COLUMNS", "HIGH_RATE", "QUASI_STATIC", "ArcCorridor", "closed_boundary", "corridor_path",
           "ligament_corridor", "read_corridor"]

COLUMNS = ("average_mm", "average_N", "inner_mm", "inner_N", "outer_mm", "outer_N")
"""The columns of a shipped corridor file."""


QUASI_STATIC, HIGH_RATE = "quasi_static", "high_rate"
"""The rates of Mattucci's full curves that corridors are shipped for (``corridors/<ligament>_<group>.csv`` and
``corridors/<ligament>_<group>_high_rate.csv``)."""


def corridor_path(ligament: str, group: str, rate: str = QUASI_STATIC) -> Path:
    """Where the corridor of ``ligament`` at ``group`` (a level, or ``pooled``) and ``rate`` is shipped."""
    suffix = "" if rate == QUASI_STATIC else f"_{rate}"
    return (data_path("validation/mattucci_ligaments/README.md").parent / "corridors"
            / f"{ligament}_{group}{suffix}.csv")


def closed_boundary(inner: np.ndarray, outer: np.ndarray) -> np.ndarray:
    """The corridor's closed boundary from ARCGen's two lines ``(x, y)``: ``inner``, then ``outer`` in the direction
    that joins its ends to ``inner``'s (the package returns the lines in either direction), distances measured on
    each axis's span."""
    span = np.ptp(np.vstack([inner, outer]), axis=0)
    span[span == 0.0] = 1.0

    def gap(a: np.ndarray, b: np.ndarray) -> float:
        return float(np.hypot(*((a - b) / span)))

    forward = gap(inner[-1], outer[0]) + gap(outer[-1], inner[0])
    backward = gap(inner[-1], outer[-1]) + gap(outer[0], inner[0])
    return np.vstack([inner, outer if forward <= backward else outer[::-1], inner[:1]])


@dataclass(frozen=True)
class ArcCorridor:
    """An ARCGen corridor in a plane (x, y) (module docstring).

    Attributes
    ----------
    average : ndarray, shape (n, 2)
        The characteristic average.
    boundary : ndarray, shape (m, 2)
        The closed boundary (first point repeated last).
    curves : int
        The number of curves it was computed from.
    source : str
        The file it was read from.
    """

    average: np.ndarray
    boundary: np.ndarray
    curves: int
    source: str

    def sections(self, x: float) -> list[tuple[float, float]]:
        """The force intervals of the region's vertical section at ``x`` (empty where the corridor does not reach)."""
        a, b = self.boundary[:-1], self.boundary[1:]
        crosses = (a[:, 0] <= x) != (b[:, 0] <= x)
        t = (x - a[crosses, 0]) / (b[crosses, 0] - a[crosses, 0])
        y = np.sort(a[crosses, 1] + t * (b[crosses, 1] - a[crosses, 1]))
        return [(float(y[k]), float(y[k + 1])) for k in range(0, y.size - 1, 2)]

    def judge(self, at: np.ndarray, values: np.ndarray) -> Corridor:
        """The corridor at the abscissae ``at`` for the values ``values`` there, as a
        :class:`~mjjoint.validation.corridor.Corridor` (``low``/``high`` the section's interval holding the value or
        nearest it, NaN where the corridor does not reach; ``mean`` the characteristic average; ``sd`` NaN; ``n``
        the curves)."""
        at, values = np.asarray(at, dtype=float), np.asarray(values, dtype=float)
        low, high = np.full(at.size, np.nan), np.full(at.size, np.nan)
        for k, (x, v) in enumerate(zip(at, values, strict=True)):
            spans = self.sections(x)
            if spans:
                low[k], high[k] = min(spans, key=lambda s: max(s[0] - v, v - s[1], 0.0))
        mean = sample_curve(self.average[:, 0], self.average[:, 1], at)
        mean[np.isnan(low)] = np.nan
        return Corridor(at=at, n=np.full(at.size, self.curves), low=low, high=high, mean=mean,
                        sd=np.full(at.size, np.nan), specimens=(), values=np.empty((0, at.size)))


def read_corridor(path: Path) -> ArcCorridor:
    """A shipped corridor file (:data:`COLUMNS`); its curve count is read from its header."""
    table = read_table(path, "corridor")
    missing = [c for c in COLUMNS if c not in table]
    if missing:
        raise InputError("corridor", f"the columns {list(COLUMNS)}", f"without {missing}", source=str(path))
    count = re.search(r": (\d+) curves", path.read_text(encoding="utf-8").split("\n", 1)[0])
    if count is None:
        raise InputError("corridor", "a first line naming its curves (': N curves')", "none", source=str(path))
    curves = int(count.group(1))
    inner = np.column_stack([table["inner_mm"], table["inner_N"]])
    outer = np.column_stack([table["outer_mm"], table["outer_N"]])
    return ArcCorridor(average=np.column_stack([table["average_mm"], table["average_N"]]),
                       boundary=closed_boundary(inner, outer), curves=curves, source=str(path))


def ligament_corridor(ligament: str, group: str, rate: str = QUASI_STATIC) -> ArcCorridor | None:
    """The shipped ARCGen corridor of ``ligament`` at ``group`` (a level, or ``pooled``) and ``rate``, in mm and N;
    None where none is shipped (fewer than 3 curves)."""
    path = corridor_path(ligament, group, rate)
    return read_corridor(path) if path.is_file() else None
