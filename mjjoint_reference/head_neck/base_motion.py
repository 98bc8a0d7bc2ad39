"""T1's prescribed motion in the reference: a pulse (:mod:`mjjoint_reference.formats.pulse`) as T1's path.

Interpolation (the format's rule, docs/CHAIN.md §8): the accelerations are linear between rows, so T1's
displacement is a cubic on each interval, integrated exactly here from rest at t = 0; ``theta`` is scipy's
not-a-knot cubic spline through the rows, whose first and second derivatives are T1's angular velocity and
acceleration. T1's angle is measured from its start (``theta(t) − theta(0)``), its initial angular velocity is the
spline's slope at 0.

In the paper's axes of the resting T1 (x2 posterior, y2 superior, angles counter-clockwise; MODEL.md §1) the
origin of T1 moves with acceleration ``(−ax, −az)`` and T1 turns by ``+theta`` (flexion is counter-clockwise there,
the head tipping toward −x2).

This is physics, so it is written independently of the engine's (``mjjoint.impact.pulse.BaseMotion``; DESIGN.md
§2a); the file reader both use is the shared format :mod:`mjjoint_reference.formats.pulse`.
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicSpline

from ..formats.pulse import Pulse

__all__ = ["BaseMotion", "rows_until"]


def rows_until(t: np.ndarray, duration: float | None) -> int:
    """How many of the pulse times ``t`` [s] lie at or before ``duration`` [s] (within a relative 1e-12 of it:
    a duration written as a row's time); all when ``duration`` is None, at least the first (the static start)."""
    if duration is None:
        return len(t)
    return max(1, int(np.searchsorted(t, duration * (1 + 1e-12), side="right")))


class BaseMotion:
    """T1's prescribed motion in the paper's axes of the resting T1 (module docstring).

    ``acceleration(t)``, ``velocity(t)``, ``position(t)``: T1's origin, (x2, y2) [m/s², m/s, m], from rest at the
    origin; ``angle(t, order)``: its rotation from the start (order 0), angular velocity (1) or acceleration (2).
    Defined on the pulse's span [0, t_last]; a time outside it is clipped to it.
    """

    def __init__(self, pulse: Pulse):
        self.pulse = pulse
        self.t = pulse.t
        self.a = np.column_stack([-pulse.ax, -pulse.az])  # (x2 posterior, y2 superior)
        h = np.diff(self.t)[:, None]
        da = np.diff(self.a, axis=0)
        # exact integration of the piecewise-linear acceleration: velocity and position at every row
        dv = self.a[:-1] * h + da * h / 2
        self.v = np.vstack([np.zeros(2), np.cumsum(dv, axis=0)])
        dx = self.v[:-1] * h + self.a[:-1] * h ** 2 / 2 + da * h ** 2 / 6
        self.x = np.vstack([np.zeros(2), np.cumsum(dx, axis=0)])
        self._spline = CubicSpline(pulse.t, pulse.theta, bc_type="not-a-knot")
        self._theta0 = float(pulse.theta[0])

    def _interval(self, t: float) -> tuple[int, float, np.ndarray]:
        """The row interval holding ``t`` (clipped to the pulse), the time into it and the acceleration's slope."""
        t = min(max(t, 0.0), float(self.t[-1]))
        k = int(np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, len(self.t) - 2))
        return k, t - float(self.t[k]), (self.a[k + 1] - self.a[k]) / (self.t[k + 1] - self.t[k])

    def acceleration(self, t: float) -> np.ndarray:
        k, tau, slope = self._interval(t)
        return self.a[k] + slope * tau

    def velocity(self, t: float) -> np.ndarray:
        k, tau, slope = self._interval(t)
        return self.v[k] + self.a[k] * tau + slope * tau ** 2 / 2

    def position(self, t: float) -> np.ndarray:
        k, tau, slope = self._interval(t)
        return self.x[k] + self.v[k] * tau + self.a[k] * tau ** 2 / 2 + slope * tau ** 3 / 6

    def angle(self, t: float, order: int = 0) -> float:
        """T1's angle from its start (0), its rate (1) or its acceleration (2) at ``t`` [rad, rad/s, rad/s²]."""
        tc = min(max(t, 0.0), float(self.t[-1]))
        value = float(self._spline(tc, order))
        return value - self._theta0 if order == 0 else value
