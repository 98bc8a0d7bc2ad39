"""The layouts an mjjoint scene shares with the compiled plugin, read from the plugin's own header.

``mjjoint/engine/native/layout.h`` is the one place each layout is stated: the tendon ``user`` fields, the
numeric ``mjjoint_options``, the tissue plugin's state (quasi-static mode and slots), the load and pulse tables,
the C0–C2 hinge's numbers, the codes stored in them and the quasi-static kernel's problem struct. Each is an
X-macro list, ``#define MJJ_<LIST>(X)`` followed by
one ``X(C_NAME, python_name)`` per number in order; the C side expands the lists into enums and this module
reads the same lists out of the file, so that a field added or moved there moves on both sides at the next
build. ``tests/engine/test_layout.py`` compares what this module reads with what the compiled library reports.

Examples
--------
>>> LAYOUT["TENDON_USER"][:3]
('id', 'kappa', 'A1')
>>> index("OPTIONS")["element_model"]
1
"""

from __future__ import annotations

import re
from pathlib import Path

__all__ = ["HEADER", "HINGE_POINTS", "LAYOUT", "NUMERIC", "PROBLEM_FIELDS", "SCHEMA_VERSION", "LayoutError", "index",
           "read_layout"]

HEADER = Path(__file__).resolve().parent / "engine" / "native" / "layout.h"
"""The header (shipped with the package)."""

_DEFINE = re.compile(r"^#define MJJ_(\w+)\((X|L)\) \\$")
_ENTRY = re.compile(r"^\s*X\((\w+), (\w+)\)( \\)?$")
_NAMED = re.compile(r"^\s*L\((\w+)\)( \\)?$")
_STRING = re.compile(r'^#define MJJ_NUMERIC_(\w+) "(\w+)"', re.MULTILINE)
_VERSION = re.compile(r"^#define MJJ_SCHEMA_VERSION (\d+)$", re.MULTILINE)
_HINGE_POINTS = re.compile(r"^#define MJJ_HINGE_POINTS (\d+)$", re.MULTILINE)


class LayoutError(RuntimeError):
    """The header cannot be read (a list not of the documented form)."""


def read_layout(path: Path = HEADER) -> tuple[dict[str, tuple[str, ...]], dict[str, str], int]:
    """The lists (name → Python names in order), the numerics' names and the schema version of ``path``.

    Raises
    ------
    LayoutError
        If a list named in ``MJJ_LAYOUTS`` is missing or not of the form ``X(C_NAME, python_name)`` per line.
    """
    lists, _, numerics, version = _parse(path)
    return lists, numerics, version


def _parse(path: Path) -> tuple[dict[str, tuple[str, ...]], dict[str, tuple[str, ...]], dict[str, str], int]:
    """:func:`read_layout`'s lists, and the C names of each list's entries."""
    text = path.read_text(encoding="utf-8")
    lists: dict[str, tuple[str, ...]] = {}
    kinds: dict[str, tuple[str, ...]] = {}
    wanted: list[str] = []
    lines = text.splitlines()
    for i, line in enumerate(lines):
        define = _DEFINE.match(line)
        if define is None:
            continue
        name, kind, entries = define.group(1), define.group(2), []
        for j, body in enumerate(lines[i + 1:], start=i + 2):
            entry = (_ENTRY if kind == "X" else _NAMED).match(body)
            if entry is None:
                raise LayoutError(f"{path}:{j}: MJJ_{name} holds {body.strip()!r}, not "
                                  + ("X(C_NAME, python_name)" if kind == "X" else "L(LIST)"))
            entries.append(entry.group(2) if kind == "X" else entry.group(1))
            if not body.endswith("\\"):  # the list's last line
                break
        if kind == "X":
            lists[name] = tuple(entries)
            kinds[name] = tuple(_ENTRY.match(body).group(1) for body in lines[i + 1:i + 1 + len(entries)])
        else:
            wanted = entries
    if not wanted:
        raise LayoutError(f"{path}: no MJJ_LAYOUTS(L) list")
    missing = [w for w in wanted if w not in lists]
    if missing:
        raise LayoutError(f"{path}: no layout MJJ_{missing[0]}(X)")
    version = _VERSION.search(text)
    if version is None:
        raise LayoutError(f"{path}: no MJJ_SCHEMA_VERSION")
    return ({w: lists[w] for w in wanted}, {w: kinds[w] for w in wanted}, dict(_STRING.findall(text)),
            int(version.group(1)))


LAYOUT, _C_NAMES, NUMERIC, SCHEMA_VERSION = _parse(HEADER)
"""Every list of the header (``LAYOUT["TENDON_USER"]`` …), the numerics' names (``NUMERIC["LOAD_TABLE"]`` …)
and the schema version of ``mjjoint_options``."""

_points = _HINGE_POINTS.search(HEADER.read_text(encoding="utf-8"))
if _points is None:
    raise LayoutError(f"{HEADER}: no MJJ_HINGE_POINTS")
HINGE_POINTS = int(_points.group(1))
"""Most (moment, rotation) points per direction of one upper-neck hinge law (``MJJ_HINGE_POINTS``): each law block
of the numeric ``mjjoint_upper_neck`` is ``MJJ_HINGE_LAW`` then this many (M, θ) of flexion, then of extension."""

PROBLEM_FIELDS: tuple[tuple[str, str], ...] = tuple(zip(_C_NAMES["PROBLEM"], LAYOUT["PROBLEM"], strict=True))
"""``(TYPE, field)`` of the quasi-static kernel's ``mjjProblem`` (``MJJ_PROBLEM``): TYPE ``INT``, ``INT_PTR`` or
``NUM_PTR``."""


def index(name: str) -> dict[str, int]:
    """Position of each entry of list ``name`` (``"TENDON_USER"`` …)."""
    return {field: i for i, field in enumerate(LAYOUT[name])}
