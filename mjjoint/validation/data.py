"""Readers of the validation data sets (``mjjoint/data/validation/``; their READMEs give the sources).

Both files are plain CSV with ``#`` comment lines. A file that cannot be read, lacks a column or holds
something other than a number where a number belongs is an :class:`~mjjoint.errors.InputError` that
names the file, the line and the column.
"""

from __future__ import annotations

import csv
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mjjoint.errors import InputError
from mjjoint.resources import data_path

SEGMENT_FILE = "validation/nightingale_segment/moment_rotation.csv"
LIGAMENT_FILE = "validation/mattucci_ligaments/quasi_static_curves.csv"
LIGAMENT_FULL_FILE = "validation/mattucci_ligaments/quasi_static_full_curves.csv"
"""The same tests' full curves, through failure (README.md there)."""
LIGAMENT_HIGH_RATE_FILE = "validation/mattucci_ligaments/high_rate_full_curves.csv"
"""The same tests' high-rate full curves (150 and 250 /s; every ligament: README.md there)."""

_SEGMENT_META = ("study", "test_id", "ref_id", "specimen", "sex", "age_y", "level", "direction")
_LIGAMENT_COLUMNS = ("ligament", "specimen", "side", "level", "excluded_in_source_average", "source_file",
                     "deflection_mm", "force_N")
DIRECTIONS = ("flexion", "extension")


@dataclass(frozen=True)
class SegmentCurve:
    """One specimen's moment–rotation curve (pure moment, one direction).

    Attributes
    ----------
    moment : ndarray
        Applied moment magnitude [N·m], increasing (samples the source left empty are dropped).
    rotation : ndarray
        Rotation magnitude of the superior vertebra [deg] at ``moment``.
    """

    study: str
    test_id: str
    specimen: str
    sex: str
    age: float
    level: str
    direction: str
    moment: np.ndarray
    rotation: np.ndarray


@dataclass(frozen=True)
class LigamentCurve:
    """One specimen's quasi-static force–deflection curve of one ligament.

    Attributes
    ----------
    deflection : ndarray
        Elongation [m] (the file is in mm; converted here, SI inside the project).
    force : ndarray
        Tensile force [N].
    excluded : bool
        The source marks the curve as left out of its published average.
    """

    ligament: str
    specimen: str
    side: str
    level: str
    excluded: bool
    deflection: np.ndarray
    force: np.ndarray


def _rows(path: Path, required: Iterable[str]) -> tuple[list[str], list[tuple[int, list[str]]]]:
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError("(file)", "a readable UTF-8 CSV file", str(exc), str(path)) from None
    lines = [(k + 1, line) for k, line in enumerate(text.splitlines()) if line.strip() and not line.startswith("#")]
    if not lines:
        raise InputError("(header)", "a header line and data rows", "an empty file", str(path))
    header = next(csv.reader([lines[0][1]]))
    missing = [c for c in required if c not in header]
    if missing:
        raise InputError(f"(header, line {lines[0][0]})", f"the columns {list(required)}", f"no {missing}", str(path))
    rows = []
    for lineno, line in lines[1:]:
        cells = next(csv.reader([line]))
        if len(cells) != len(header):
            raise InputError(f"(line {lineno})", f"{len(header)} cells like the header", len(cells), str(path))
        rows.append((lineno, cells))
    if not rows:
        raise InputError("(rows)", "at least one data row", 0, str(path))
    return header, rows


def _number(cell: str, column: str, lineno: int, path: Path) -> float:
    try:
        value = float(cell)
    except ValueError:
        raise InputError(f"{column} (line {lineno})", "a number", cell, str(path)) from None
    if not np.isfinite(value):
        raise InputError(f"{column} (line {lineno})", "a finite number", cell, str(path))
    return value


def load_segment_curves(path: str | Path | None = None) -> list[SegmentCurve]:
    """Per-specimen moment–rotation curves (default: the shipped Nightingale C6–C7/C7–T1 set).

    The header holds the metadata columns and then one column per moment [N·m]; an empty cell is a
    moment the specimen's record does not reach.
    """
    p = Path(path) if path is not None else data_path(SEGMENT_FILE)
    header, rows = _rows(p, _SEGMENT_META)
    moment_cols = [c for c in header if c not in _SEGMENT_META]
    moments = np.array([_number(c, "(header)", 1, p) for c in moment_cols])
    if moments.size < 2 or np.any(np.diff(moments) <= 0.0) or moments[0] != 0.0:
        raise InputError("(header)", "moment columns increasing from 0 N m", moment_cols[:3], str(p))
    curves = []
    for lineno, cells in rows:
        meta = dict(zip(header, cells, strict=True))
        if meta["direction"] not in DIRECTIONS:
            raise InputError(f"direction (line {lineno})", f"one of {DIRECTIONS}", meta["direction"], str(p))
        values = [meta[c] for c in moment_cols]
        keep = [k for k, v in enumerate(values) if v.strip()]
        if len(keep) < 2 or keep != list(range(len(keep))):
            raise InputError(f"rotations (line {lineno})", "values from 0 N m on, empty cells only at the end",
                             values[:3], str(p))
        rot = np.array([_number(values[k], moment_cols[k], lineno, p) for k in keep])
        curves.append(SegmentCurve(meta["study"], meta["test_id"], meta["specimen"], meta["sex"],
                                   _number(meta["age_y"], "age_y", lineno, p), meta["level"], meta["direction"],
                                   moments[keep], rot))
    return curves


def load_ligament_curves(path: str | Path | None = None, *, full: bool = False) -> list[LigamentCurve]:
    """Per-specimen ligament force–deflection curves (default: the shipped Mattucci quasi-static set, each curve up
    to the onset of damage; ``full``: the same tests' full curves, through failure).

    Long format: one row per sample; consecutive rows of the same (ligament, specimen, side, level)
    form one curve, in the file's order.
    """
    p = Path(path) if path is not None else data_path(LIGAMENT_FULL_FILE if full else LIGAMENT_FILE)
    header, rows = _rows(p, _LIGAMENT_COLUMNS)
    groups: dict[tuple[str, str, str, str], dict] = {}
    for lineno, cells in rows:
        r = dict(zip(header, cells, strict=True))
        if r["excluded_in_source_average"] not in ("0", "1"):
            raise InputError(f"excluded_in_source_average (line {lineno})", "0 or 1",
                             r["excluded_in_source_average"], str(p))
        key = (r["ligament"], r["specimen"], r["side"], r["level"])
        g = groups.setdefault(key, {"excluded": r["excluded_in_source_average"] == "1", "x": [], "F": []})
        g["x"].append(_number(r["deflection_mm"], "deflection_mm", lineno, p) * 1e-3)
        g["F"].append(_number(r["force_N"], "force_N", lineno, p))
    out = []
    for (lig, spec, side, level), g in groups.items():
        if len(g["x"]) < 2:
            raise InputError(f"{lig} {spec}{side} {level}", "a curve of at least 2 samples", len(g["x"]), str(p))
        out.append(LigamentCurve(lig, spec, side, level, g["excluded"], np.array(g["x"]), np.array(g["F"])))
    return out
