"""The T1 pulse of an impact run: the file format ``eddy-pulse/1`` and the prescribed base motion.

A pulse CSV prescribes T1's sagittal motion (docs/CHAIN.md §8)::

    # units: t=ms ax=g az=g theta=deg
    t,ax,az,theta
    0,0,0,0
    ...

``ax`` is T1's anterior acceleration, ``az`` its acceleration along the crash-test z axis, which points
**inferior** (SAE J211, as crash data come), ``theta`` T1's rotation, flexion positive. Allowed units:
``t`` s or ms, ``ax``/``az`` m/s2 or g (9.80665 m/s²), ``theta`` rad or deg. The accelerations are kinematic
(gravity is not in them: the run applies it), in an inertial frame that moves with the sled's initial speed.
Times start at 0 and increase. In MuJoCo's axes (X anterior, Z superior, +Y the flexion axis) the base
moves with acceleration (ax, −az) and turns by theta; the accelerations are linear between rows, theta a cubic
spline through the rows (its second derivative is the prescribed angular acceleration).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline

from mjjoint.errors import InputError
from mjjoint.units import STANDARD_GRAVITY

__all__ = ["MIN_ROWS", "PLAUSIBLE_PEAK_G", "UNITS", "BaseMotion", "Pulse", "implausible_peak", "output_rows",
           "read_pulse"]

UNITS = {"t": {"s": 1.0, "ms": 1e-3}, "ax": {"m/s2": 1.0, "g": STANDARD_GRAVITY},
         "az": {"m/s2": 1.0, "g": STANDARD_GRAVITY}, "theta": {"rad": 1.0, "deg": math.pi / 180.0}}
"""Allowed units per column and their factor to SI."""

COLUMNS = ("t", "ax", "az", "theta")


@dataclass(frozen=True)
class Pulse:
    """A T1 pulse in SI: times [s], accelerations [m/s²] (anterior, crash-z = inferior), rotation [rad]."""

    t: np.ndarray
    ax: np.ndarray
    az: np.ndarray
    theta: np.ndarray
    source: str = ""
    units: dict[str, str] | None = None
    """The unit of each column as the file states it (``{"t": "ms", "ax": "g", ...}``); None where the pulse was
    not read from a file."""


PLAUSIBLE_PEAK_G = (5.0, 200.0)
"""The peak T1 acceleration [g] of a crash pulse, roughly: frontal sled and vehicle pulses reach some g to some tens
of g at T1 (the NBDL 15 g volunteers' mean T1 pulse peaks at 29.2 g), head impacts a few hundred. A peak outside
this range is as likely a units line that does not match the numbers (that NBDL pulse labelled m/s2 peaks at
29.2 m/s2 = 2.97 g; a pulse in m/s2 labelled g at hundreds of g) as an intended run (a low-speed sub-injury test
may peak at 2-4 g): it is noticed (:func:`implausible_peak`), not refused."""


def implausible_peak(pulse: Pulse) -> str | None:
    """A notice where the pulse's peak acceleration is implausible for a crash pulse in the units its file states
    (:data:`PLAUSIBLE_PEAK_G`): the peak in the file's own units and in g, and what the units line may mean; None
    where it is plausible, the pulse is still, or it was not read from a file."""
    if pulse.units is None:
        return None
    column = "ax" if np.max(np.abs(pulse.ax)) >= np.max(np.abs(pulse.az)) else "az"
    peak = float(np.max(np.abs(getattr(pulse, column))))
    low, high = PLAUSIBLE_PEAK_G
    peak_g = peak / STANDARD_GRAVITY
    if peak == 0.0 or low <= peak_g <= high:
        return None
    unit = pulse.units[column]
    stated = peak / UNITS[column][unit]
    other = "g" if unit == "m/s2" else "m/s2"
    return (f"{pulse.source}: the pulse's peak acceleration is {stated:.4g} {unit} ({column}; {peak_g:.3g} g), "
            f"implausibly {'low' if peak_g < low else 'high'} for a crash pulse ({low:g} ... {high:g} g); if its "
            f"numbers are in {other}, state '{column}={other}' in its units line")


MIN_ROWS = 4
"""Fewest data rows of a pulse (theta's not-a-knot spline needs four)."""

_UNITS_HELP = "a comment line '# units: t=ms ax=g az=g theta=deg' (t s|ms, ax/az m/s2|g, theta rad|deg)"


def _units_line(comments: list[str], source: str) -> dict[str, float]:
    """The factors to SI from the one ``units:`` comment among ``comments`` (their text after '#', stripped)."""
    found = [c for c in comments if c.lower().startswith("units:")]
    if len(found) != 1:
        raise InputError("units", _UNITS_HELP if not found else "one units line",
                         "no units line" if not found else f"{len(found)} units lines", source=source)
    factors = {}
    for item in found[0][len("units:"):].split():
        name, sep, unit = item.partition("=")
        if not sep or name not in UNITS or unit not in UNITS[name]:
            allowed = ", ".join(f"{k}={'|'.join(v)}" for k, v in UNITS.items())
            raise InputError("units", allowed, item, source=source)
        factors[name] = UNITS[name][unit]
    missing = [c for c in COLUMNS if c not in factors]
    if missing:
        raise InputError("units", f"a unit for every column {COLUMNS}", f"none for {missing}", source=source)
    return factors


def _number(text: str, column: str, line: int, source: str) -> float:
    """One table value: a finite number, else an error naming its column and the file's line (from 1)."""
    try:
        value = float(text)
    except ValueError:
        raise InputError(f"{column} (line {line})", "a number", text.strip(), source=source) from None
    if not math.isfinite(value):
        raise InputError(f"{column} (line {line})", "a finite number", text.strip(), source=source)
    return value


def read_pulse(path: str | Path) -> Pulse:
    """Read a pulse CSV (module docstring) and convert it to SI.

    A line whose first non-blank character is '#' is a comment; exactly one comment is the units line; blank lines
    are skipped; the rest is the CSV table (a header, then at least :data:`MIN_ROWS` rows of as many values).
    The reference's reader (:mod:`mjjoint_reference.pulse`, written apart) accepts and refuses the same files.

    Raises
    ------
    InputError
        Naming the file and the field: ``(file)`` (unreadable, not UTF-8), ``units`` (none, more than one, a unit
        not allowed), ``header`` (a missing column), ``rows`` (fewer than 4), ``rows (line k)`` (a row of another
        length), ``<column> (line k)`` (a non-number, a non-finite value, a first time not 0, times that do not
        increase); k is the file's line, from 1 (as every table reader names rows).
    """
    source = str(path)
    try:
        lines = Path(path).read_text(encoding="utf-8-sig").splitlines()  # a BOM (Excel, Notepad) is read as none
    except OSError as exc:
        raise InputError("(file)", "a readable pulse CSV", exc.strerror or str(exc), source=source) from None
    except UnicodeDecodeError:
        raise InputError("(file)", "a pulse CSV in UTF-8 text", "not UTF-8 text", source=source) from None
    stripped = [ln.strip() for ln in lines]
    factors = _units_line([ln.lstrip("#").strip() for ln in stripped if ln.startswith("#")], source)
    numbered = [(n, ln) for n, ln in enumerate(stripped, start=1) if ln and not ln.startswith("#")]
    table_rows = list(csv.reader(ln for _, ln in numbered))
    line = [n for n, _ in numbered[1:]]  # the file's line of each data row
    if not table_rows:
        raise InputError("header", f"a header row {','.join(COLUMNS)}", "an empty table", source=source)
    header = [h.strip() for h in table_rows[0]]
    missing = [c for c in COLUMNS if c not in header]
    if missing:
        raise InputError("header", f"the columns {','.join(COLUMNS)}", f"missing {missing}", source=source)
    body = table_rows[1:]
    if len(body) < MIN_ROWS:
        raise InputError("rows", f"at least {MIN_ROWS} data rows (theta's cubic spline)", len(body), source=source)
    for n, row in zip(line, body, strict=True):
        if len(row) != len(header):
            raise InputError(f"rows (line {n})", f"{len(header)} values (the header's)", len(row), source=source)
    raw = {c: np.array([_number(row[header.index(c)], c, n, source) for n, row in zip(line, body, strict=True)])
           for c in COLUMNS}
    cols = {c: raw[c] * factors[c] for c in COLUMNS}
    if cols["t"][0] != 0.0:
        raise InputError(f"t (line {line[0]})", "0: a pulse starts at the impact", raw["t"][0], source=source)
    steps = np.diff(cols["t"])
    if np.any(steps <= 0):
        k = int(np.flatnonzero(steps <= 0)[0])
        unit = next(u for u, f in UNITS["t"].items() if f == factors["t"])
        raise InputError(f"t (line {line[k + 1]})", f"times that increase: after line {line[k]}'s {raw['t'][k]:g} "
                         f"{unit}", f"{raw['t'][k + 1]:g} {unit}", source=source)
    names = {c: next(u for u, f in UNITS[c].items() if f == factors[c]) for c in COLUMNS}
    return Pulse(cols["t"], cols["ax"], cols["az"], cols["theta"], source, names)


def output_rows(t: np.ndarray, duration: float | None) -> np.ndarray:
    """The pulse times ``t`` [s] a run of ``duration`` [s] records: every row at or before it (a relative 1e-12
    over it counts as at it: a duration typed as a row's time), all of them when ``duration`` is None. The
    reference selects the same rows (:func:`mjjoint_reference.head_neck.solve_head_neck`)."""
    if duration is None:
        return t.copy()
    return t[:max(1, int(np.searchsorted(t, duration * (1 + 1e-12), side="right")))]


class BaseMotion:
    """The prescribed motion of T1 from a pulse: accelerations in MuJoCo axes (X, Z, about Y) at any time.

    After the pulse's last row the accelerations are held at their last values.
    """

    def __init__(self, pulse: Pulse):
        self.pulse = pulse
        self._spline = CubicSpline(pulse.t, pulse.theta, bc_type="not-a-knot")

    @property
    def duration(self) -> float:
        return float(self.pulse.t[-1])

    def acceleration(self, t: float) -> np.ndarray:
        """(a_X, a_Z, α_Y) [m/s², rad/s²] at time ``t``: MuJoCo X anterior, Z superior, Y the flexion axis."""
        p = self.pulse
        tc = min(max(t, 0.0), float(p.t[-1]))
        return np.array([np.interp(tc, p.t, p.ax), -np.interp(tc, p.t, p.az), float(self._spline(tc, 2))])

    def table(self) -> tuple[np.ndarray, np.ndarray]:
        """The rows as the engine plugin's pulse table holds them: times [s] (m,) and (a_X, a_Z, c2, c3) (m, 4).

        a_X, a_Z: the rows of :meth:`acceleration`'s linear interpolation; c2, c3: the rotation spline's quadratic
        and cubic coefficients on the interval that starts at the row (0 on the last row), from which the plugin
        evaluates α_Y = 2 c2 + 6 c3 (t − t_row) with scipy's arithmetic.
        """
        p = self.pulse
        coefficients = np.zeros((len(p.t), 2))
        coefficients[:-1] = self._spline.c[[1, 0]].T
        return p.t.copy(), np.column_stack([p.ax, -p.az, coefficients])

    def initial_velocity(self) -> np.ndarray:
        """(v_X, v_Z, ω_Y) at t = 0: zero translation (the frame moves with the sled), the spline's rate."""
        return np.array([0.0, 0.0, float(self._spline(0.0, 1))])

    def rotation(self, t: np.ndarray) -> np.ndarray:
        """T1's prescribed angle [rad] (the spline) at times ``t``."""
        return self._spline(np.clip(t, 0.0, self.duration))
