"""The reference's reader of a T1 pulse (``eddy-pulse/1``, docs/CHAIN.md §8) and T1's prescribed motion.

The file::

    # units: t=ms ax=g az=g theta=deg
    t,ax,az,theta
    0,0,0,0
    ...

``ax``: T1's anterior acceleration; ``az``: its acceleration along the crash-test z axis, which points
**inferior** (SAE J211); ``theta``: T1's rotation, flexion positive. Units: ``t`` s | ms, ``ax``/``az`` m/s2 | g
(9.80665 m/s²), ``theta`` rad | deg. The accelerations are kinematic (gravity is the model's) in a frame that moves
with the sled's initial speed: T1 starts at rest there. Times start at 0 and increase.

Interpolation (the format's rule): the accelerations are linear between rows, so T1's displacement is a cubic on
each interval, integrated exactly here from rest at t = 0; ``theta`` is scipy's not-a-knot cubic spline through the
rows, whose first and second derivatives are T1's angular velocity and acceleration. T1's angle is measured from
its start (``theta(t) − theta(0)``), its initial angular velocity is the spline's slope at 0.

In the paper's axes of the resting T1 (x2 posterior, y2 superior, angles counter-clockwise; MODEL.md §1) the
origin of T1 moves with acceleration ``(−ax, −az)`` and T1 turns by ``+theta`` (flexion is counter-clockwise there,
the head tipping toward −x2).

This module is written independently of the engine's reader (it never imports mjjoint).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline

from .errors import InputError

__all__ = ["PULSE_COLUMNS", "STANDARD_GRAVITY", "BaseMotion", "Pulse", "read_pulse", "rows_until"]

#: The unit g of a pulse file [m/s²].
STANDARD_GRAVITY = 9.80665

PULSE_COLUMNS = ("t", "ax", "az", "theta")

_FACTORS = {"t": {"s": 1.0, "ms": 1e-3},
            "ax": {"m/s2": 1.0, "g": STANDARD_GRAVITY},
            "az": {"m/s2": 1.0, "g": STANDARD_GRAVITY},
            "theta": {"rad": 1.0, "deg": math.pi / 180.0}}

_UNITS_HELP = "'# units: t=ms ax=g az=g theta=deg' (t s|ms, ax and az m/s2|g, theta rad|deg)"

#: Fewest rows of a pulse (the not-a-knot spline needs four).
MIN_ROWS = 4


@dataclass(frozen=True)
class Pulse:
    """A T1 pulse in SI: times [s], anterior and crash-z (inferior) accelerations [m/s²], rotation [rad]."""

    t: np.ndarray
    ax: np.ndarray
    az: np.ndarray
    theta: np.ndarray
    source: str = ""

    def __len__(self) -> int:
        return len(self.t)


def _units(comments: list[str], source: str) -> dict[str, float]:
    lines = [c for c in comments if c.lower().startswith("units:")]
    if not lines:
        raise InputError("units", f"a comment line {_UNITS_HELP}", "no units line", source)
    if len(lines) > 1:
        raise InputError("units", "one units line", f"{len(lines)} units lines", source)
    factors: dict[str, float] = {}
    for item in lines[0][len("units:"):].split():
        name, sep, unit = item.partition("=")
        if not sep or name not in _FACTORS or unit not in _FACTORS[name]:
            raise InputError("units", _UNITS_HELP, item, source)
        factors[name] = _FACTORS[name][unit]
    missing = [c for c in PULSE_COLUMNS if c not in factors]
    if missing:
        raise InputError("units", f"a unit for each of {', '.join(PULSE_COLUMNS)}", f"none for {', '.join(missing)}",
                         source)
    return factors


def read_pulse(path) -> Pulse:
    """Read and check a pulse CSV (module docstring); values in SI.

    Raises
    ------
    InputError
        Naming the file and the field: ``(file)``, ``units``, ``header``, ``rows``, or ``<column> (line k)`` (k the
        file's line, from 1, as every table reader names rows) for a value that is not a finite number, a first time
        that is not 0, times that do not increase.
    """
    source = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8-sig")  # a BOM (Excel, Notepad) is read as none
    except OSError as exc:
        raise InputError("(file)", "a readable pulse CSV", exc.strerror or str(exc), source) from None
    except UnicodeDecodeError:
        raise InputError("(file)", "a pulse CSV in UTF-8 text", "not UTF-8 text", source) from None
    comments, data, lines = [], [], []
    for n, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if stripped.startswith("#"):
            comments.append(stripped.lstrip("#").strip())
        elif stripped:
            data.append(stripped)
            lines.append(n)  # the file's line: every table reader names rows so
    factors = _units(comments, source)
    if not data:
        raise InputError("header", f"a header row {','.join(PULSE_COLUMNS)}", "no table", source)
    rows = list(csv.reader(data))
    header = [h.strip() for h in rows[0]]
    missing = [c for c in PULSE_COLUMNS if c not in header]
    if missing:
        raise InputError("header", f"the columns {','.join(PULSE_COLUMNS)}", ",".join(header), source)
    body = rows[1:]
    if len(body) < MIN_ROWS:
        raise InputError("rows", f"at least {MIN_ROWS} data rows (theta's cubic spline)", len(body), source)
    columns = {}
    for name in PULSE_COLUMNS:
        i = header.index(name)
        values = np.empty(len(body))
        for k, row in enumerate(body):
            where = f"(line {lines[k + 1]})"
            if len(row) != len(header):
                raise InputError(f"rows {where}", f"{len(header)} values", len(row), source)
            try:
                values[k] = float(row[i])
            except ValueError:
                raise InputError(f"{name} {where}", "a number", row[i].strip(), source) from None
            if not math.isfinite(values[k]):
                raise InputError(f"{name} {where}", "a finite number", row[i].strip(), source)
        columns[name] = values * factors[name]
    t = columns["t"]
    if t[0] != 0.0:
        raise InputError(f"t (line {lines[1]})", "0 (a pulse starts at the impact)", float(t[0]), source)
    bad = np.flatnonzero(np.diff(t) <= 0.0)
    if bad.size:
        k = int(bad[0]) + 1
        raise InputError(f"t (line {lines[k + 1]})", f"a time after line {lines[k]}'s {t[k - 1]:.9g} s (times "
                         "increase)", float(t[k]), source)
    return Pulse(t, columns["ax"], columns["az"], columns["theta"], source)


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
