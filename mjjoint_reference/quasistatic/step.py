"""What one quasi-static load step needs, and the record of how a solver handled it."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class StepInput:
    """Loads and velocity data of one load step (MODEL.md §9).

    The channel velocity is ``v = v0 + w · (x − x_prev)``: the implicit backward
    difference has ``w = 1/dt, v0 = 0``; the lagged scheme and the static step have
    ``w = 0`` and ``v0`` given (zero for the static step).

    Attributes
    ----------
    loads : (float, float, float)
        F(1,3), F(2,3) on C7 at the load point, in (x2, y2) components, and M3.
    w : float
        Weight of the implicit velocity, 1/dt or 0.
    x_prev : ndarray, shape (m,)
        Law deflections of the previous step.
    v0 : ndarray, shape (m,)
        Explicit part of the channel velocities.
    """

    loads: tuple[float, float, float]
    w: float
    x_prev: np.ndarray
    v0: np.ndarray

    def velocity(self, x):
        """Channel velocities at law deflections ``x``."""
        return self.v0 + self.w * (x - self.x_prev)


@dataclass
class SolveRecord:
    """Convergence record of one load step.

    Attributes
    ----------
    converged : bool
    reason : str
        Why the solver stopped.
    iterations : int
        Newton iterations (full system) or residual evaluations (reduced system).
    residual_inf : list of float
        max |residual| after each iteration (the first entry: at the initial guess).
    step_rel : list of float
        Relative size of each accepted Newton step.
    damping : list of float
        Line-search factor of each accepted step (1 = full Newton step).
    """

    converged: bool = False
    reason: str = ""
    iterations: int = 0
    residual_inf: list[float] = field(default_factory=list)
    step_rel: list[float] = field(default_factory=list)
    damping: list[float] = field(default_factory=list)
