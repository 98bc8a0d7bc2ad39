"""The backtracking line search shared by the reference's Newton solvers (MODEL.md §7)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..joint.curves import FacetRangeError

#: Below this max |residual| the residual is at rounding level and any Newton step is acceptable.
RESIDUAL_TOL = 1e-9
#: The smallest step fraction tried before the line search gives up.
MIN_DAMPING = 2.0**-12


@dataclass
class Trial:
    """An accepted point along the Newton direction: ``z + lam·delta``, its residual and parts."""

    lam: float
    z: np.ndarray
    r: np.ndarray
    parts: object
    rn: float


def line_search(residual, z, delta, rn: float, step, *, backtrack: bool = True) -> Trial | None:
    """Halve the step from 1 until max |residual| falls (Armijo on max |r|) or is below tolerance.

    Parameters
    ----------
    residual : callable
        ``residual(z, step) -> (r, parts)``; may raise :class:`FacetRangeError`.
    backtrack : bool
        False: try the full step only (a chord step, which the caller refreshes instead).

    Returns
    -------
    Trial or None
        None when no step fraction down to ``MIN_DAMPING`` reduces the residual.
    """
    lam = 1.0
    while True:
        trial = z + lam * delta
        try:
            r_t, parts_t = residual(trial, step)
            rn_t = float(np.abs(r_t).max())
        except FacetRangeError:
            r_t, parts_t, rn_t = None, None, math.inf
        if rn_t <= (1.0 - 1e-4 * lam) * rn or rn_t <= RESIDUAL_TOL or not backtrack:
            return Trial(lam, trial, r_t, parts_t, rn_t) if r_t is not None else None
        lam *= 0.5
        if lam < MIN_DAMPING:
            return None
