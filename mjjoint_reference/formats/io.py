"""Reading the joint JSON and the loads CSV, writing the result CSV (MODEL.md §11)."""

from __future__ import annotations

import csv
import json
import math
import os
import tempfile
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError, UnknownKeyWarning

LOAD_COLUMNS = ("t", "F13", "F23", "M3")


def read_json(path: str, what: str):
    """The parsed JSON object of the file ``path`` (``what`` names the kind of file in errors).

    Raises
    ------
    InputError
        If the file cannot be read or is not valid JSON.
    """
    try:
        with open(path, encoding="utf-8-sig") as fh:  # a BOM (Excel, Notepad) is no character of the file
            return json.load(fh)  # NaN and Infinity literals parse; the field checks name them
    except OSError as exc:
        raise InputError("(file)", f"a readable {what} file", exc.strerror, source=path) from None
    except UnicodeDecodeError:
        raise InputError("(file)", f"a {what} file in UTF-8 text", "not UTF-8 text", source=path) from None
    except json.JSONDecodeError as exc:
        raise InputError("(file)", f"valid JSON ({exc.msg}: line {exc.lineno}, column {exc.colno})", ...,
                         source=path) from None


def load_description(source, parse, what: str):
    """``parse`` a description given as an object or a JSON file; errors and unknown-key warnings
    from a file are attributed to it."""
    if isinstance(source, dict):
        return parse(source)
    path = str(source)
    obj = read_json(path, what)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", UnknownKeyWarning)
        try:
            parsed = parse(obj)
        except InputError as exc:
            raise exc.in_file(path) from None
    for w in caught:  # the same warnings, attributed to the file
        message = f"{path}: {w.message}" if issubclass(w.category, UnknownKeyWarning) else w.message
        warnings.warn(message, w.category, stacklevel=3)
    return parsed


@dataclass(frozen=True)
class Loads:
    """A load history (MODEL.md §11 loads CSV).

    Attributes
    ----------
    t, F13, F23, M3 : ndarray, shape (m,)
        Time, the load on C7 at (2,2) in (x2, y2) components, and the couple M3.
        Row 0 is the static initial state.
    units : str or None
        The units stated by a ``# units:`` comment, if any.
    """

    t: np.ndarray
    F13: np.ndarray
    F23: np.ndarray
    M3: np.ndarray
    units: str | None = None

    def __len__(self) -> int:
        return len(self.t)

    def row(self, k: int) -> tuple[float, float, float]:
        return (float(self.F13[k]), float(self.F23[k]), float(self.M3[k]))

    @classmethod
    def from_arrays(cls, t, F13, F23, M3, units: str | None = None, source: str | None = None) -> Loads:
        """Validated loads from arrays (times strictly increasing, every value finite)."""
        cols = {}
        for name, values in zip(LOAD_COLUMNS, (t, F13, F23, M3), strict=False):
            arr = np.asarray(values, dtype=float).ravel()
            bad = np.flatnonzero(~np.isfinite(arr))
            if bad.size:
                raise InputError(f"{name} (data row {bad[0] + 1})", "a finite number", float(arr[bad[0]]), source)
            cols[name] = arr
        sizes = {len(v) for v in cols.values()}
        if len(sizes) != 1 or 0 in sizes:
            raise InputError("(rows)", "at least one row, with all four columns", sorted(sizes), source)
        steps = np.diff(cols["t"])
        if np.any(steps <= 0.0):
            k = int(np.flatnonzero(steps <= 0.0)[0]) + 1
            raise InputError(f"t (data row {k + 1})", "times that strictly increase",
                             f"{cols['t'][k]:.9g} after {cols['t'][k - 1]:.9g}", source)
        return cls(cols["t"], cols["F13"], cols["F23"], cols["M3"], units)

    def checked_against(self, joint_units: str, source: str | None = None) -> Loads:
        """Raise if the stated units differ from the joint's (never a silent conversion)."""
        if self.units is not None and self.units != joint_units:
            raise InputError("# units", f"the joint file's units '{joint_units}'", self.units, source)
        return self


def read_csv_table(path: str, what: str, check_header):
    """Rows of numbers under a header line; ``#`` lines are comments, blank lines skipped.

    Parameters
    ----------
    path : str
    what : str
        The kind of file, for errors (``"loads CSV"``).
    check_header : callable
        Called with the stripped header names; raises :class:`InputError` if they are wrong.

    Returns
    -------
    header : list of str
    data : ndarray, shape (rows, len(header))
    units : str or None
        The units stated by a comment ``# units: ...``, if any.
    """
    units = None
    rows = []
    header = None
    try:
        with open(path, encoding="utf-8-sig", newline="") as fh:  # a BOM (Excel, Notepad) is read as none
            for lineno, line in enumerate(fh, start=1):
                text = line.strip()
                if not text:
                    continue
                if text.startswith("#"):
                    body = text[1:].strip()
                    if body.lower().startswith("units:"):
                        units = body.split(":", 1)[1].strip()
                    continue
                fields = next(csv.reader([text]))
                if header is None:
                    header = [f.strip() for f in fields]
                    check_header(header)
                    continue
                if len(fields) != len(header):
                    raise InputError(f"(line {lineno})", f"{len(header)} comma-separated values", text, path)
                try:
                    rows.append([float(f) for f in fields])
                except ValueError:
                    raise InputError(f"(line {lineno})", "numbers", text, path) from None
    except OSError as exc:
        raise InputError("(file)", f"a readable {what} file", exc.strerror, path) from None
    except UnicodeDecodeError:
        raise InputError("(file)", f"a {what} in UTF-8 text", "not UTF-8 text", path) from None
    if header is None or not rows:
        raise InputError("(rows)", f"a header {','.join(header or LOAD_COLUMNS)} and at least one row", None, path)
    return header, np.array(rows), units


def data_lines(path) -> list[int]:
    """The file's line number (from 1) of each data row of a table :func:`read_csv_table` reads (its rows, in
    order): what every table reader names a row by."""
    lines, header = [], False
    with open(path, encoding="utf-8-sig", newline="") as fh:
        for lineno, line in enumerate(fh, start=1):
            text = line.strip()
            if not text or text.startswith("#"):
                continue
            if header:
                lines.append(lineno)
            header = True
    return lines


def load_loads(source, joint_units: str | None = None) -> Loads:
    """Read a loads CSV: header ``t,F13,F23,M3``; ``#`` lines are comments.

    A comment ``# units: lb-in-s`` states the units; if ``joint_units`` is given and
    differs, that is an error.
    """
    path = str(source)

    def check_header(header):
        if sorted(header) != sorted(LOAD_COLUMNS) or len(header) != 4:
            raise InputError("(header)", "the columns t,F13,F23,M3", ",".join(header), path)

    header, data, units = read_csv_table(path, "loads CSV", check_header)
    order = [header.index(c) for c in LOAD_COLUMNS]
    try:
        loads = Loads.from_arrays(*(data[:, k] for k in order), units=units, source=path)
    except InputError as exc:  # a row of the file is named by its line, as every table reader names rows
        name, sep, row = exc.field.partition(" (data row ")
        if not sep:
            raise
        line = data_lines(path)[int(row.rstrip(")")) - 1]
        raise InputError(f"{name} (line {line})", exc.allowed, exc.got, path) from None
    if joint_units is not None:
        loads.checked_against(joint_units, path)
    return loads


def write_csv_atomic(path, columns: dict[str, np.ndarray], comments: list[str] = ()) -> None:
    """Write a CSV completely or not at all (temporary file, then rename).

    Parameters
    ----------
    path : path-like
    columns : dict
        Column name → 1-D array, all of one length.
    comments : list of str
        Lines written first, each prefixed with ``# ``.
    """
    path = Path(path)
    names = list(columns)
    data = np.column_stack([np.asarray(columns[k], dtype=float) for k in names]) if names else np.empty((0, 0))
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent or ".")
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as fh:
            for line in comments:
                fh.write(f"# {line}\n")
            fh.write(",".join(names) + "\n")
            for row in data:
                fh.write(",".join(_fmt(v) for v in row) + "\n")
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _umask() -> int:
    """The process's file-creation mask (mkstemp's files are private; results are not)."""
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _fmt(value: float) -> str:
    if math.isfinite(value) and value == int(value) and abs(value) < 1e15:
        return str(int(value))
    return repr(float(value))
