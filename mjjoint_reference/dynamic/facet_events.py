"""Facets that open and close in the dynamic references (MODEL.md §17.1): the contact modes, their events and the
closing impact.

Each level has a third contact coordinate, the gap ``h`` along the facets' common normal (:mod:`.kinematics`). A
dynamic system that supports opening provides, at a state ``y = (positions, velocities)`` (its ``n_accel``
accelerations first, then any multipliers), the Newton–Euler rows ``a @ (accelerations, multipliers) = b`` with
**every** gap acceleration and **every** facet force as a column (``h_cols``, ``f8_cols``: their column indices;
position ``c`` of ``y`` has its rate at ``n_accel + c``). A level is

* **closed**: ``ḧ = 0`` (its gap column dropped), F8 unknown; it **opens** when F8 falls through 0
  (event ``F8 = 0``, direction −);
* **open**: F8 = 0 (its force column dropped), ``h`` free; it **closes** when ``h`` reaches ``−η``
  (event ``h + η = 0``, direction −; ``η`` = :data:`GAP_HYSTERESIS` × the system's size, which keeps a level
  that has just opened from closing again on a round-off dip of ``h`` below 0).

**Closing impact law**: perfectly inelastic in the normal direction, frictionless, momentum-consistent. The closing
level's gap is set to 0 and its normal rate ``ḣ⁻`` to 0 by a normal impulse ``Λ`` at the contact point; the
impulsive Newton–Euler equations of every body (the same matrix ``a``, no finite force contributing during the
impact) give the velocity jumps, the other closed levels' impulses (their ``ḣ`` stays 0: bilateral during the
impact) and any other multiplier's impulse. A level whose F8 at the new state comes out negative (it would pull)
opens at once. Both events are located by scipy's root finding on the integrator's continuous extension (to
4 × machine epsilon in time on that extension, whose own error is of the order of the integration tolerance);
at most :data:`MAX_EVENTS` per load interval (chattering is reported, not hidden).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError

#: The closing event fires at ``h = −η`` with η this fraction of the system's size (round-off of ``h`` after an
#: opening is 1e-26 of the size and below; the overlap accepted at a closing, then projected to 0, 1e-12).
GAP_HYSTERESIS = 1e-12

#: Events (openings and closings) allowed per load interval before the run stops as chattering.
MAX_EVENTS = 200

#: The facet contact of a dynamic run: the paper's (F8 of either sign) or one-sided (module docstring).
FACET_KINDS = ("bilateral", "unilateral")


def check_facets(facets: str) -> None:
    """Raise :class:`~.errors.InputError` unless ``facets`` is one of :data:`FACET_KINDS`."""
    if facets not in FACET_KINDS:
        raise InputError("facets", f"one of {FACET_KINDS}", facets)


@dataclass(frozen=True)
class FacetEvent:
    """One opening or closing: when, which level (0-based), what, and the normal impulse of a closing (the system's
    units; 0 at an opening)."""

    t: float
    level: int
    kind: str
    impulse: float = 0.0

    def as_dict(self) -> dict:
        return {"t": self.t, "level": self.level + 1, "kind": self.kind, "impulse": self.impulse}


def solve_modes(a: np.ndarray, b: np.ndarray, h_cols, f8_cols, is_open: np.ndarray) -> np.ndarray:
    """The solution of ``a @ x = b`` (every column) with closed levels' gap columns and open levels' force columns
    fixed at 0 (module docstring): the square system of the remaining columns."""
    if not len(h_cols):  # bilateral: every column
        return np.linalg.solve(a, b)
    drop = {int(h) for h, o in zip(h_cols, is_open, strict=True) if not o}
    drop |= {int(f) for f, o in zip(f8_cols, is_open, strict=True) if o}
    keep = [c for c in range(a.shape[1]) if c not in drop]
    x = np.zeros(a.shape[1])
    x[keep] = np.linalg.solve(a[:, keep], b)
    return x


class FacetModes:
    """The open/closed state of every level of a system and its transitions (module docstring).

    Parameters
    ----------
    system
        With ``equations_full(t, y, loads) -> (a, b)``, ``h_cols``, ``f8_cols``, ``n_accel`` and ``size``, and
        an attribute ``open`` (bool per level) that its right-hand side reads; this object owns it.
    equations : callable, optional
        ``equations(t, y, loads) -> (a, b)`` in place of ``system.equations_full``.
    """

    def __init__(self, system, equations=None):
        self.system = system
        self.equations = equations or system.equations_full
        self.h_cols = np.asarray(system.h_cols, dtype=int)
        self.f8_cols = np.asarray(system.f8_cols, dtype=int)
        self.n_accel = int(system.n_accel)
        self.eta = GAP_HYSTERESIS * float(system.size)
        self.events: list[FacetEvent] = []
        system.open = np.zeros(len(self.h_cols), dtype=bool)
        self._cache: tuple | None = None

    @property
    def open(self) -> np.ndarray:
        return self.system.open

    def solution(self, t: float, y: np.ndarray, loads) -> np.ndarray:
        """Accelerations and multipliers at ``(t, y)`` in the current modes (cached for the events of one step)."""
        key = (t, y.tobytes(), np.asarray(loads, dtype=float).tobytes(), self.open.tobytes())
        if self._cache is None or self._cache[0] != key:
            a, b = self.equations(t, y, loads)
            self._cache = (key, solve_modes(a, b, self.h_cols, self.f8_cols, self.open))
        return self._cache[1]

    def event_functions(self, loads_at) -> list:
        """Terminal, decreasing event functions of the current modes, one per level: F8 (closed) or ``h + η`` (open).
        ``loads_at(t)`` gives the loads at time ``t``."""
        out = []
        for k in range(len(self.h_cols)):
            if self.open[k]:
                def g(_t, yy, k=k):
                    return float(yy[self.h_cols[k]]) + self.eta
            else:
                def g(t, yy, k=k):
                    return float(self.solution(t, yy, loads_at(t))[self.f8_cols[k]])
            g.terminal, g.direction = True, -1.0
            out.append(g)
        return out

    def switch(self, t: float, y: np.ndarray, loads, level: int) -> np.ndarray:
        """Apply level ``level``'s event at ``(t, y)``: an opening (no jump), or a closing (the gap projected to 0,
        the inelastic impulse), then open every closed level whose F8 would pull. Returns the new state."""
        y = np.array(y, dtype=float)
        if not self.open[level]:
            self.open[level] = True
            self.events.append(FacetEvent(float(t), level, "opens"))
            return y
        h = self.h_cols[level]
        y[h] = 0.0
        rate = float(y[self.n_accel + h])
        self.open[level] = False
        a, _ = self.equations(t, y, loads)
        jump = solve_modes(a, a[:, h] * rate, self.h_cols, self.f8_cols, self.open)  # Δḣ = −ḣ⁻ on the level
        y[self.n_accel:] += jump[:self.n_accel]
        y[self.n_accel + h] = 0.0
        self.events.append(FacetEvent(float(t), level, "closes", float(jump[self.f8_cols[level]])))
        forces = self.solution(t, y, loads)[self.f8_cols]
        for k in np.flatnonzero(~self.open & (forces < 0.0)):
            self.open[k] = True
            self.events.append(FacetEvent(float(t), int(k), "opens"))
        return y


__all__ = ["FACET_KINDS", "GAP_HYSTERESIS", "MAX_EVENTS", "FacetEvent", "FacetModes", "check_facets", "solve_modes"]
