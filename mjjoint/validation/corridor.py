"""Corridors from per-specimen curves at fixed abscissae (docs/VALIDATION.md §2).

Method, stated once and used for every data set:

1. each specimen's curve is read at the chosen abscissae (moments, or deflections) by linear
   interpolation on its *monotone envelope*: samples whose abscissa does not exceed every earlier
   one are dropped, so a recording's jitter (the ligament curves' first tenths of a millimetre) cannot
   fold the curve back; a specimen contributes only where its record reaches the abscissa (no
   extrapolation);
2. at each abscissa the corridor is the specimens' **range** ``[min, max]`` (what a model must lie in to
   pass), with their **mean ± SD** (sample SD, ``ddof = 1``) reported beside it;
3. an abscissa with fewer than ``min_specimens`` contributing specimens has no corridor.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


def monotone_envelope(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The samples of ``(x, y)`` whose ``x`` exceeds every earlier ``x`` (step 1 above)."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    running = np.maximum.accumulate(x)
    keep = np.ones(x.size, dtype=bool)
    keep[1:] = x[1:] > running[:-1]
    return x[keep], y[keep]


def sample_curve(x: np.ndarray, y: np.ndarray, at: np.ndarray) -> np.ndarray:
    """``y`` at the abscissae ``at`` (NaN where the record does not reach), on the monotone envelope."""
    xe, ye = monotone_envelope(x, y)
    at = np.asarray(at, dtype=float)
    out = np.interp(at, xe, ye)
    out[(at < xe[0]) | (at > xe[-1])] = np.nan
    return out


@dataclass(frozen=True)
class Corridor:
    """A corridor at fixed abscissae.

    Attributes
    ----------
    at : ndarray
        The abscissae.
    n : ndarray of int
        Specimens contributing at each abscissa.
    low, high : ndarray
        The specimens' range (NaN where ``n < min_specimens``).
    mean, sd : ndarray
        Their mean and sample standard deviation (same NaN rule).
    specimens : tuple of str
        Labels of the curves, in the order of ``values``' rows.
    values : ndarray, shape (curves, abscissae)
        Every specimen's value at every abscissa (NaN where it does not reach).
    """

    at: np.ndarray
    n: np.ndarray
    low: np.ndarray
    high: np.ndarray
    mean: np.ndarray
    sd: np.ndarray
    specimens: tuple[str, ...]
    values: np.ndarray

    def defined(self) -> np.ndarray:
        """Where the corridor exists."""
        return np.isfinite(self.low)


def corridor(curves: Sequence[tuple[str, np.ndarray, np.ndarray]], at: Sequence[float],
             min_specimens: int = 3) -> Corridor:
    """The corridor of ``curves`` (``(label, x, y)`` each) at the abscissae ``at``.

    Parameters
    ----------
    curves : sequence of (str, ndarray, ndarray)
    at : sequence of float
    min_specimens : int
        Fewest contributing specimens for a corridor (default 3; at least 2, for an SD).
    """
    if min_specimens < 2:
        raise ValueError("min_specimens must be at least 2")
    at = np.asarray(at, dtype=float)
    values = np.array([sample_curve(x, y, at) for _, x, y in curves]).reshape(len(curves), at.size)
    n = np.sum(np.isfinite(values), axis=0)
    ok = n >= min_specimens
    low = np.full(at.size, np.nan)
    high, mean, sd = low.copy(), low.copy(), low.copy()
    if np.any(ok):
        v = values[:, ok]
        low[ok] = np.nanmin(v, axis=0)
        high[ok] = np.nanmax(v, axis=0)
        mean[ok] = np.nanmean(v, axis=0)
        sd[ok] = np.nanstd(v, axis=0, ddof=1)
    return Corridor(at, n, low, high, mean, sd, tuple(c[0] for c in curves), values)
