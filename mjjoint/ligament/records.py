"""Records of ligament tensile tests (Chapter III): time, deflection, load; CSV in and out.

A record is one test: the samples of time ``t``, deflection ``x`` (elongation from the
pre-stressed state, Fig. 3.1), load ``F`` and, optionally, the deflection velocity
``xdot``. A CSV file holds one or more tests, one sample per row::

    test,t,x,F[,xdot]
    184,0.0,0.0,2.37
    184,0.00025,0.00025,2.51
    ...

Rows of one test need not be contiguous; within a test they are taken in file order.
Every check names the offending column (:class:`~mjjoint.errors.InputError`): a missing
column, a value that is not a finite number, times that do not increase within a test,
too few samples, a deflection that never changes. Errors in a file
(:class:`RecordFileError`) start with the file's name and give the line::

    t184.csv: field 't': expected strictly increasing times within a test (test 184);
    got 0.01475 then 0.001 at samples 59, 60 (lines 61, 62)

Examples
--------
>>> r = Record("1", np.linspace(0, 1, 11), np.linspace(0, 0.05, 11), np.linspace(2, 9, 11))
>>> check_record(r).n
11
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from mjjoint import units
from mjjoint.errors import InputError
from mjjoint.output.files import write_text_atomic

__all__ = ["COLUMNS", "MIN_SAMPLES", "Record", "RecordFileError", "check_record", "convert_record", "read_records",
           "records_in", "write_records"]

FloatArray = NDArray[np.float64]

COLUMNS: tuple[str, ...] = ("test", "t", "x", "F")
"""Required CSV columns: test id, time, deflection, load."""
MIN_SAMPLES = 10
"""Fewest samples per test: the five Eq 2.1 constants, their standard errors (n − 5
degrees of freedom) and the velocity estimate's smallest window (5) need at least this."""
_EXPECTED_FILE = "a readable CSV file of ligament test records (columns " + ",".join(COLUMNS) + "[,xdot])"


class RecordFileError(InputError):
    """An :class:`~mjjoint.errors.InputError` in a records file: the message starts with the file.

    Parameters
    ----------
    source : str
        The file, as it was named.
    field, allowed, got
        As for :class:`~mjjoint.errors.InputError`.

    Examples
    --------
    >>> str(RecordFileError("d.csv", "x", "a header with the columns test,t,x,F[,xdot]"))
    "d.csv: field 'x': expected a header with the columns test,t,x,F[,xdot]"
    """

    def __init__(self, source: str, field: str, allowed: str, got: object = ...) -> None:
        super().__init__(field, allowed, got)
        self.source = source
        self.args = (f"{source}: {self.args[0]}",)


class _Text(str):
    """A description given as an error's ``got``: shown as it is, without quotes."""

    def __repr__(self) -> str:
        return str(self)


def _num(value: float) -> str:
    """A number for a message: 6 significant digits."""
    return f"{float(value):.6g}"


def _pair(a: float, b: float) -> tuple[str, str]:
    """Two numbers for a message, with the fewest digits (6, 10 or 17) that show whether they differ."""
    for digits in (6, 10, 17):
        sa, sb = f"{float(a):.{digits}g}", f"{float(b):.{digits}g}"
        if (sa == sb) == (a == b):
            break
    return sa, sb


@dataclass(frozen=True)
class Record:
    """One test's samples (arrays of equal length ``n``, in one unit system).

    Attributes
    ----------
    test : str
        Test id (Appendix C's test number for the paper's tests).
    t, x, F : ndarray, shape (n,)
        Time, deflection and load.
    xdot : ndarray, shape (n,), optional
        Deflection velocity, when it was measured or is known.
    """

    test: str
    t: FloatArray
    x: FloatArray
    F: FloatArray
    xdot: FloatArray | None = None

    @property
    def n(self) -> int:
        """Number of samples."""
        return len(self.t)


def check_record(record: Record, *, lines: Sequence[int] | None = None) -> Record:
    """Validate a record and return it with float64 arrays.

    Parameters
    ----------
    record : Record
    lines : sequence of int, optional
        The file line of each sample, quoted in the messages beside the sample index.

    Raises
    ------
    InputError
        Naming the column: ``t``, ``x``, ``F`` or ``xdot`` with a NaN or infinite value,
        or arrays of different lengths; ``t`` with fewer than :data:`MIN_SAMPLES` samples
        or times that do not strictly increase; ``x`` that is constant.
    """
    test = str(record.test)

    def where(*samples: int) -> str:
        at = ", ".join(str(k) for k in samples)
        text = f"sample{'s' if len(samples) > 1 else ''} {at}"
        if lines is not None:
            text += f" (line{'s' if len(samples) > 1 else ''} {', '.join(str(lines[k]) for k in samples)})"
        return text

    cols = {"t": record.t, "x": record.x, "F": record.F}
    if record.xdot is not None:
        cols["xdot"] = record.xdot
    arrays = {c: np.asarray(np.ravel(v), dtype=float) for c, v in cols.items()}
    for c, a in arrays.items():
        bad = np.flatnonzero(~np.isfinite(a))
        if bad.size:
            raise InputError(c, f"finite numbers (test {test})", _Text(f"{a[bad[0]]} at {where(int(bad[0]))}"))
    n = len(arrays["t"])
    for c, a in arrays.items():
        if len(a) != n:
            raise InputError(c, f"{n} samples, as many as column 't' (test {test})", len(a))
    if n < MIN_SAMPLES:
        raise InputError("t", f"at least {MIN_SAMPLES} samples per test (test {test})", n)
    steps = np.diff(arrays["t"])
    if np.any(steps <= 0.0):
        k = int(np.flatnonzero(steps <= 0.0)[0])
        earlier, later = _pair(arrays["t"][k], arrays["t"][k + 1])
        raise InputError("t", f"strictly increasing times within a test (test {test})",
                         _Text(f"{earlier} then {later} at {where(k, k + 1)}"))
    x = arrays["x"]
    if np.ptp(x) <= 1e-12 * max(float(np.max(np.abs(x))), math.ulp(1.0)):
        raise InputError("x", f"a deflection that varies within the test (test {test})",
                         _Text(f"constant {_num(x[0])}"))
    return Record(test, arrays["t"], x, arrays["F"], arrays.get("xdot"))


def read_records(path: str | Path, stated: list[str | None] | None = None) -> list[Record]:
    """Read the tests of a CSV file with columns ``test,t,x,F`` and optionally ``xdot``.

    Leading lines that start with ``#`` are comments; ``# units: X`` states the units (put into
    ``stated[0]`` if a list is given; :func:`records_in` applies the units rule).

    Returns
    -------
    list of Record
        One per test id, in order of first appearance, each checked (:func:`check_record`).

    Raises
    ------
    RecordFileError
        Naming the file, the column and the line: a file that cannot be read, a missing
        column, a value that is not a number, or a test that fails :func:`check_record`.
    """
    source = str(path)
    try:
        with Path(path).open(newline="", encoding="utf-8-sig") as fh:  # a BOM (Excel, Notepad) is read as none
            return _read(fh, source, stated)
    except OSError as exc:
        raise RecordFileError(source, "(file)", _EXPECTED_FILE, _Text(exc.strerror or str(exc))) from None
    except UnicodeDecodeError:
        raise RecordFileError(source, "(file)", _EXPECTED_FILE, _Text("a file that is not UTF-8 text")) from None
    except RecordFileError:
        raise
    except InputError as exc:
        raise RecordFileError(source, exc.field, exc.allowed, exc.got) from None


def records_in(path: str | Path, to_units: str) -> tuple[list[Record], units.Reading]:
    """The records of a CSV file in ``to_units``, by the one units rule (:func:`mjjoint.units.read_in`).

    A file that states its units (a leading comment ``# units: lb-in-s`` or ``# units: N-m-s``)
    is converted to ``to_units``; one that states none is read in ``to_units``.

    Returns
    -------
    records : list of Record
    reading : Reading
        The units the file is in and the notice to print.
    """
    stated: list[str | None] = [None]
    records = read_records(path, stated)
    reading = units.read_in(stated[0], to_units, source=str(path), used_by="those of --units")
    return [convert_record(r, reading.units, to_units) for r in records], reading


def convert_record(record: Record, from_units: str, to_units: str) -> Record:
    """``record`` with time in s, deflection (and velocity) and load converted between unit systems."""
    if from_units == to_units:
        return record
    return Record(record.test, record.t, units.length(record.x, from_units, to_units),
                  units.force(record.F, from_units, to_units),
                  None if record.xdot is None else units.velocity(record.xdot, from_units, to_units))


def _leading_comments(fh: Iterable[str], stated: list[str | None]) -> tuple[list[str], int]:
    """The lines of ``fh`` after its leading ``#`` comment lines, and how many were skipped; a comment
    ``# units: X`` is put into ``stated[0]``."""
    lines = list(fh)
    skipped = 0
    while skipped < len(lines) and lines[skipped].lstrip().startswith("#"):
        body = lines[skipped].strip()[1:].strip()
        if body.lower().startswith("units:"):
            stated[0] = body.split(":", 1)[1].strip()
        skipped += 1
    return lines[skipped:], skipped


def _read(fh: Iterable[str], source: str, stated: list[str | None] | None = None) -> list[Record]:
    """The checked records of an open CSV file (:func:`read_records`)."""
    body, offset = _leading_comments(fh, stated if stated is not None else [None])
    reader = csv.DictReader(body)
    header = [h.strip() for h in (reader.fieldnames or [])]
    missing = [c for c in COLUMNS if c not in header]
    if missing:
        raise RecordFileError(source, missing[0], "a header with the columns " + ",".join(COLUMNS) + "[,xdot]",
                              _Text(",".join(header) if header else "an empty file"))
    reader.fieldnames = header
    with_xdot = "xdot" in header
    numeric = ["t", "x", "F", *(["xdot"] if with_xdot else [])]
    data: dict[str, dict[str, list[float]]] = {}
    lines: dict[str, list[int]] = {}
    for row in reader:
        line = reader.line_num + offset
        test = (row["test"] or "").strip()
        if not test:
            raise InputError("test", "a test id on every row", _Text(f"none at line {line}"))
        cols = data.setdefault(test, {c: [] for c in numeric})
        lines.setdefault(test, []).append(line)
        for c in numeric:
            text = (row[c] or "").strip()
            try:
                cols[c].append(float(text))
            except ValueError:
                raise InputError(c, "numbers", _Text(f"{text!r} at line {line}")) from None
    if not data:
        raise InputError("t", "at least one data row", 0)
    return [check_record(Record(test, np.array(c["t"]), np.array(c["x"]), np.array(c["F"]),
                                np.array(c["xdot"]) if with_xdot else None), lines=lines[test])
            for test, c in data.items()]


def write_records(records: Iterable[Record], path: str | Path, *, xdot: bool = False,
                  units_stated: str | None = None) -> None:
    """Write records as CSV ``test,t,x,F`` (and ``xdot`` if asked and every record has it).

    Numbers are written with ``repr`` (round-trip exact); ``units_stated`` is written first as the
    comment ``# units: ...``, which :func:`records_in` reads.
    """
    recs: Sequence[Record] = list(records)
    if xdot and any(r.xdot is None for r in recs):
        raise InputError("xdot", "a velocity in every record (to write the xdot column)")
    fh = io.StringIO()
    if units_stated is not None:
        fh.write(f"# units: {units_stated}\n")
    w = csv.writer(fh, lineterminator="\n")
    w.writerow([*COLUMNS, *(["xdot"] if xdot else [])])
    for r in recs:
        for k in range(r.n):
            row = [r.test, repr(float(r.t[k])), repr(float(r.x[k])), repr(float(r.F[k]))]
            if xdot:
                row.append(repr(float(r.xdot[k])))  # type: ignore[index]
            w.writerow(row)
    write_text_atomic(Path(path), fh.getvalue())
