"""The T1 pulse file ``eddy-pulse/1`` (docs/CHAIN.md §8): a pure file format, read here for both sides.

The file::

    # units: t=ms ax=g az=g theta=deg
    t,ax,az,theta
    0,0,0,0
    ...

``ax``: T1's anterior acceleration; ``az``: its acceleration along the crash-test z axis, which points
**inferior** (SAE J211, as crash data come); ``theta``: T1's rotation, flexion positive. Units: ``t`` s | ms,
``ax``/``az`` m/s2 | g (9.80665 m/s²), ``theta`` rad | deg. The accelerations are kinematic (gravity is the model's)
in a frame that moves with the sled's initial speed. Times start at 0 and increase.

This module reads the file into SI arrays and nothing more: it holds no physics (DESIGN.md §2a), so the engine
side imports it (``mjjoint.impact.pulse``) and a bug in it shows in ``tests/impact/test_pulse.py``'s hand-written
expectations, not in a cross-check. What the rows mean as a motion is written twice: the reference's
:mod:`mjjoint_reference.head_neck.base_motion` and the engine's ``BaseMotion``.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError

__all__ = ["COLUMNS", "MIN_ROWS", "STANDARD_GRAVITY", "UNITS", "Pulse", "read_pulse"]

#: The unit g of a pulse file [m/s²] (the engine's ``mjjoint.units.STANDARD_GRAVITY``, checked equal by the tests).
STANDARD_GRAVITY = 9.80665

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

    def __len__(self) -> int:
        return len(self.t)


MIN_ROWS = 4
"""Fewest data rows of a pulse (theta's not-a-knot spline needs four)."""

_UNITS_HELP = "a comment line '# units: t=ms ax=g az=g theta=deg' (t s|ms, ax/az m/s2|g, theta rad|deg)"


def _units_line(comments: list[str], source: str) -> dict[str, float]:
    """The factors to SI from the one ``units:`` comment among ``comments`` (their text after '#', stripped)."""
    found = [c for c in comments if c.lower().startswith("units:")]
    if len(found) != 1:
        raise InputError("units", _UNITS_HELP if not found else "one units line",
                         "no units line" if not found else f"{len(found)} units lines", source)
    factors = {}
    for item in found[0][len("units:"):].split():
        name, sep, unit = item.partition("=")
        if not sep or name not in UNITS or unit not in UNITS[name]:
            allowed = ", ".join(f"{k}={'|'.join(v)}" for k, v in UNITS.items())
            raise InputError("units", allowed, item, source)
        factors[name] = UNITS[name][unit]
    missing = [c for c in COLUMNS if c not in factors]
    if missing:
        raise InputError("units", f"a unit for every column {COLUMNS}", f"none for {missing}", source)
    return factors


def _number(text: str, column: str, line: int, source: str) -> float:
    """One table value: a finite number, else an error naming its column and the file's line (from 1)."""
    try:
        value = float(text)
    except ValueError:
        raise InputError(f"{column} (line {line})", "a number", text.strip(), source) from None
    if not math.isfinite(value):
        raise InputError(f"{column} (line {line})", "a finite number", text.strip(), source)
    return value


def read_pulse(path: str | Path) -> Pulse:
    """Read a pulse CSV (module docstring) and convert it to SI.

    A line whose first non-blank character is '#' is a comment; exactly one comment is the units line; blank lines
    are skipped; the rest is the CSV table (a header, then at least :data:`MIN_ROWS` rows of as many values).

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
        raise InputError("(file)", "a readable pulse CSV", exc.strerror or str(exc), source) from None
    except UnicodeDecodeError:
        raise InputError("(file)", "a pulse CSV in UTF-8 text", "not UTF-8 text", source) from None
    stripped = [ln.strip() for ln in lines]
    factors = _units_line([ln.lstrip("#").strip() for ln in stripped if ln.startswith("#")], source)
    numbered = [(n, ln) for n, ln in enumerate(stripped, start=1) if ln and not ln.startswith("#")]
    table_rows = list(csv.reader(ln for _, ln in numbered))
    line = [n for n, _ in numbered[1:]]  # the file's line of each data row
    if not table_rows:
        raise InputError("header", f"a header row {','.join(COLUMNS)}", "an empty table", source)
    header = [h.strip() for h in table_rows[0]]
    missing = [c for c in COLUMNS if c not in header]
    if missing:
        raise InputError("header", f"the columns {','.join(COLUMNS)}", f"missing {missing}", source)
    body = table_rows[1:]
    if len(body) < MIN_ROWS:
        raise InputError("rows", f"at least {MIN_ROWS} data rows (theta's cubic spline)", len(body), source)
    for n, row in zip(line, body, strict=True):
        if len(row) != len(header):
            raise InputError(f"rows (line {n})", f"{len(header)} values (the header's)", len(row), source)
    raw = {c: np.array([_number(row[header.index(c)], c, n, source) for n, row in zip(line, body, strict=True)])
           for c in COLUMNS}
    cols = {c: raw[c] * factors[c] for c in COLUMNS}
    if cols["t"][0] != 0.0:
        raise InputError(f"t (line {line[0]})", "0: a pulse starts at the impact", raw["t"][0], source)
    steps = np.diff(cols["t"])
    if np.any(steps <= 0):
        k = int(np.flatnonzero(steps <= 0)[0])
        unit = next(u for u, f in UNITS["t"].items() if f == factors["t"])
        raise InputError(f"t (line {line[k + 1]})", f"times that increase: after line {line[k]}'s {raw['t'][k]:g} "
                         f"{unit}", f"{raw['t'][k + 1]:g} {unit}", source)
    names = {c: next(u for u, f in UNITS[c].items() if f == factors[c]) for c in COLUMNS}
    return Pulse(cols["t"], cols["ax"], cols["az"], cols["theta"], source, names)
