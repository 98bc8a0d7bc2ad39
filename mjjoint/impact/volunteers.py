"""The volunteers a head–neck run is compared with: the shipped NBDL frontal severities and their rated channels.

A volunteers' folder (the shipped ``mjjoint/data/neck/nbdl_15g`` and ``nbdl_8g``, or a user's of the same layout,
docs/VALIDATION.md "Ratings") holds, per channel of :data:`CHANNELS`:

* ``channels/<channel>.csv``: ``t_ms`` and one column per volunteer, in the channel's unit (its header's units line);
* ``corridors/<channel>.csv``: the ARCGen characteristic average and inner and outer corridors of those curves
  (columns ``average_t_ms, average, inner_t_ms, inner, outer_t_ms, outer``; written by
  :mod:`mjjoint.tools.nbdl_corridors` with the ``arcgen-python`` package).

The channels are in the model's axes (laboratory X anterior, Z superior, rotations about +Y flexion positive) and a
run's values for each come from its history columns (:meth:`Channel.model`); nothing here knows a scene, so every
head–neck scene is compared the same way.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from mjjoint.errors import InputError
from mjjoint.resources import data_path
from mjjoint.units import STANDARD_GRAVITY

__all__ = ["CHANNELS", "SEVERITIES", "Channel", "Corridor", "Severity", "Volunteers", "read_table", "read_volunteers",
           "severity_of_pulse"]


@dataclass(frozen=True)
class Severity:
    """A shipped NBDL frontal severity: ``key`` (``"15g"``), ``label`` (``"15 g"``), its data folder under
    ``mjjoint/data`` and its volunteers' PIDs (the source's order)."""

    key: str
    label: str
    folder: str
    pids: tuple[str, ...]

    @property
    def pulse(self) -> str:
        """Its mean T1 pulse (``eddy-pulse/1``) under ``mjjoint/data``."""
        return f"{self.folder}/pulse_t1_mean.csv"

    @property
    def path(self) -> Path:
        """Its data folder (the volunteers' folder, module docstring)."""
        return Path(str(resources.files("mjjoint") / "data" / self.folder))


SEVERITIES = {
    "15g": Severity("15g", "15 g", "neck/nbdl_15g", ("1635", "1636", "1637", "1638", "1639", "1641", "1644")),
    "8g": Severity("8g", "8 g", "neck/nbdl_8g",
                   ("1587", "1588", "1590", "1592", "1593", "1594", "1595", "1596", "1597", "1649")),
}
"""The shipped NBDL frontal severities (their folders' README.md: source, commit, terms, units)."""


def severity_of_pulse(pulse: str | Path) -> Severity | None:
    """The shipped severity whose mean T1 pulse ``pulse`` is (the same file), None for any other pulse."""
    path = Path(pulse)
    if not path.is_file():
        return None
    for severity in SEVERITIES.values():
        if path.resolve() == data_path(severity.pulse).resolve():
            return severity
    return None


@dataclass(frozen=True)
class Channel:
    """A rated channel: its file name ``key``, what it is (``label``), its ``unit``, how the model's value is taken
    from a run's history columns (``from_columns``), and how the volunteers' curves were made (``transcription``)."""

    key: str
    label: str
    unit: str
    from_columns: Callable[[dict[str, np.ndarray]], np.ndarray]
    transcription: str

    def model(self, columns: dict[str, np.ndarray]) -> np.ndarray:
        """The run's values of this channel, in :attr:`unit`, at the rows of ``columns``."""
        return np.asarray(self.from_columns(columns), dtype=float)


def _from_start_mm(name: str) -> Callable[[dict[str, np.ndarray]], np.ndarray]:
    return lambda c: (c[name] - c[name][0]) * 1e3


CHANNELS = (
    Channel("head_rot_deg", "head rotation (flexion +)", "deg", lambda c: c["head_rot_deg"],
            "the source's Head YrotDisp [deg]"),
    Channel("head_x_rel_t1_mm", "head CG x displacement relative to T1 (anterior +)", "mm",
            _from_start_mm("head_x_rel_T1"),
            "the source's Head XDisp - T1 XDisp [mm] at 8 g (both relative to the sled: the sled's motion cancels), "
            "its Head XDisp at 15 g (already relative to T1; README.md)"),
    Channel("head_z_rel_t1_mm", "head CG z displacement relative to T1", "mm", _from_start_mm("head_z_rel_T1"),
            "the source's Head ZDisp - T1 ZDisp [mm] at 8 g, its Head ZDisp at 15 g (already relative to T1), sign "
            "as in the source (superior +: README.md)"),
    Channel("head_ax_g", "head CG x acceleration (anterior +)", "g", lambda c: c["head_ax"] / STANDARD_GRAVITY,
            "the source's Head XAccel [g]"),
    Channel("head_az_g", "head CG z acceleration", "g", lambda c: c["head_az"] / STANDARD_GRAVITY,
            "the source's Head ZAccel [g], sign as in the source (read as superior +: README.md)"),
    Channel("head_alpha_rad_s2", "head angular acceleration (flexion +)", "rad/s2", lambda c: c["head_alpha"],
            "the source's Head YrotAccel [rad/s2]"),
    Channel("t1_rot_deg", "T1 rotation (flexion +)", "deg", lambda c: c["T1_rot_deg"],
            "the source's T1 YrotDisp, in deg (at 8 g the source's numbers are rad: converted)"),
)
"""The channels compared with the volunteers, each rated (:mod:`mjjoint.impact.ratings`)."""


@dataclass(frozen=True)
class Corridor:
    """An ARCGen corridor of one channel [t s, value in the channel's unit]: the characteristic average and the
    inner and outer corridors, each an (n, 2) array."""

    average: np.ndarray
    inner: np.ndarray
    outer: np.ndarray


@dataclass(frozen=True)
class Volunteers:
    """A volunteers' folder read: per channel key, the times [s], the curves (times × volunteers), the volunteers'
    names, and the ARCGen corridor."""

    folder: Path
    name: str
    t: dict[str, np.ndarray]
    curves: dict[str, np.ndarray]
    pids: dict[str, tuple[str, ...]]
    corridors: dict[str, Corridor]

    @property
    def end_s(self) -> float:
        """The volunteers' last time [s] (the latest of the channels')."""
        return max(float(t[-1]) for t in self.t.values())


def read_table(path: Path, field: str) -> dict[str, np.ndarray]:
    """A numbers-only CSV (``#`` comment lines, one header line) as columns; a missing file, an empty table or a
    value that is not a number is an :class:`InputError` naming ``path`` and ``field``."""
    if not path.is_file():
        raise InputError(field, f"the file {path.name} in {path.parent}", "missing", source=str(path))
    lines = [ln for ln in path.read_text(encoding="utf-8").splitlines() if ln.strip() and not ln.startswith("#")]
    if len(lines) < 3:
        raise InputError(field, "a header line and at least 2 rows of numbers", f"{max(0, len(lines) - 1)} rows",
                         source=str(path))
    header = [h.strip() for h in lines[0].split(",")]
    try:
        table = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]])
    except ValueError:
        raise InputError(field, f"rows of {len(header)} numbers", "a value that is not a number",
                         source=str(path)) from None
    if table.ndim != 2 or table.shape[1] != len(header) or not np.all(np.isfinite(table)):
        raise InputError(field, f"rows of {len(header)} finite numbers", "another shape or a non-finite value",
                         source=str(path))
    return {h: table[:, i] for i, h in enumerate(header)}


def _column(table: dict[str, np.ndarray], name: str, path: Path, field: str) -> np.ndarray:
    if name not in table:
        raise InputError(f"{field}.{name}", f"a column '{name}'", f"the columns {list(table)}", source=str(path))
    return table[name]


def read_volunteers(folder: Path, name: str | None = None) -> Volunteers:
    """Read a volunteers' folder (module docstring) for every channel of :data:`CHANNELS`.

    Raises
    ------
    InputError
        Naming the file and the field: a channel's file or corridor file missing, a column missing, times that do not
        rise, fewer than 2 volunteers.
    """
    folder = Path(folder)
    t, curves, pids, corridors = {}, {}, {}, {}
    for channel in CHANNELS:
        path = folder / "channels" / f"{channel.key}.csv"
        table = read_table(path, channel.key)
        times = _column(table, "t_ms", path, channel.key)
        names = tuple(k for k in table if k != "t_ms")
        if len(names) < 2:
            raise InputError(channel.key, "t_ms and at least 2 volunteers' columns", list(table), source=str(path))
        if np.any(np.diff(times) <= 0):
            raise InputError(f"{channel.key}.t_ms", "rising times", "times that do not rise", source=str(path))
        t[channel.key], pids[channel.key] = times * 1e-3, names
        curves[channel.key] = np.column_stack([table[k] for k in names])
        path = folder / "corridors" / f"{channel.key}.csv"
        table = read_table(path, f"corridor {channel.key}")
        parts = [np.column_stack([_column(table, f"{part}_t_ms", path, channel.key) * 1e-3,
                                  _column(table, part, path, channel.key)]) for part in ("average", "inner", "outer")]
        corridors[channel.key] = Corridor(*parts)
    return Volunteers(folder, name or str(folder), t, curves, pids, corridors)
