"""Each element's peak force in an impact against the published failure force of its level: the margin.

The failure forces are the peak forces of Mattucci's quasi-static ligament tests
(``mjjoint/data/neck/ligament_failure.csv``, its README): for an element of level ``C5-C6`` the mean over that level's
tests (the source's excluded curves left out) where the level has tests, else the mean over all cervical levels,
each stated with its ``n``. Eddy's posterior arch group (his element 7) is the sum of flavum, interspinous and both
capsules, an assumption, where the level has no capsule element of its own (:data:`OWN_ELEMENTS`; the
physiological neck's levels have one, docs/CHAIN.md §9: there the group is flavum + interspinous); the discs have
no verified compressive failure data (:data:`DISC_NOTE`), which the output says.
The margin is failure force / peak force: above 1 the element stayed below the mean failure force of its tests.
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass
from functools import cache

import numpy as np

from mjjoint.resources import data_path

__all__ = ["ALL_LEVELS", "DISC_ELEMENTS", "FAILURE_DATA", "FAILURE_GROUPS", "OWN_ELEMENTS", "FailureForce",
           "TestedPart", "element_margins", "failure_force", "failure_tests", "lowest_margin"]

FAILURE_DATA = "neck/ligament_failure.csv"
ALL_LEVELS = "all levels"
"""The ``level`` of a part whose mean is taken over every cervical level (its own level has no test)."""
FAILURE_GROUPS = {"anterior_longitudinal_ligament": (("anterior_longitudinal", 1.0),),
                  "posterior_longitudinal_ligament": (("posterior_longitudinal", 1.0),),
                  "posterior_arch_ligaments": (("ligamentum_flavum", 1.0), ("interspinous", 1.0), ("capsular", 2.0)),
                  "capsular_ligaments": (("capsular", 2.0),)}
"""Eddy's ligament elements, and the capsule element of the physiological neck (both sides), and the tested ligaments
whose mean failure forces add up to theirs (the posterior arch group: flavum, interspinous and both capsules, an
assumption)."""
OWN_ELEMENTS = {"capsular": "capsular_ligaments"}
"""A tested ligament that leaves the posterior arch group's sum where the level carries it as this element."""
DISC_ELEMENTS = ("disc_anterior", "disc_posterior")
DISC_NOTE = ("no verified compressive failure data, no margin: the one disc failure force found in a public copy "
             "(Yoganandan et al. 1996, Med. Eng. Phys. 18:289, abstract: cervical intervertebral disc units failed "
             "in axial tension at 569 +/- 54 N) is a tensile failure of the whole disc unit, while Eddy's disc "
             "elements carry compression (mjjoint/data/neck/README.md)")


@dataclass(frozen=True)
class TestedPart:
    """One tested ligament's share of an element's failure force: its weight, mean peak force [N], number of tests
    and the level they are of (:data:`ALL_LEVELS` where the element's own level has none)."""

    ligament: str
    weight: float
    mean_N: float
    n: int
    level: str


@dataclass(frozen=True)
class FailureForce:
    """An element's failure force [N] at a level, the sum of its :class:`TestedPart` means times their weights."""

    element: str
    level: str
    force_N: float
    parts: tuple[TestedPart, ...]

    def basis(self) -> str:
        """Where the number comes from, e.g. ``capsular x2: 189.3 N, n = 22, all levels (no C6-C7 test)``."""
        out = []
        for p in self.parts:
            weight = f" x{p.weight:g}" if p.weight != 1.0 else ""
            where = p.level if p.level != ALL_LEVELS else f"all levels (no {self.level} test)"
            out.append(f"{p.ligament}{weight}: {p.mean_N:.1f} N, n = {p.n}, {where}")
        return "; ".join(out)


@cache
def _read_failure_tests() -> tuple[tuple[str, tuple[tuple[str, float], ...]], ...]:
    """:func:`failure_tests`' content, read once per process (immutable)."""
    rows = [ln.split(",") for ln in data_path(FAILURE_DATA).read_text(encoding="utf-8").splitlines()
            if ln and not ln.startswith("#")][1:]
    out: dict[str, list[tuple[str, float]]] = {}
    for ligament, _, level, excluded, force, _ in rows:
        if excluded == "0":
            out.setdefault(ligament, []).append((level, float(force)))
    return tuple((ligament, tuple(tests)) for ligament, tests in out.items())


def failure_tests() -> dict[str, list[tuple[str, float]]]:
    """The (level, peak force [N]) of every Mattucci test not excluded from the source's average, per ligament."""
    return {ligament: list(tests) for ligament, tests in _read_failure_tests()}


def failure_force(element: str, level: str, tests: dict[str, list[tuple[str, float]]] | None = None,
                  level_elements: Collection[str] = ()) -> FailureForce:
    """The failure force of ligament element ``element`` (a key of :data:`FAILURE_GROUPS`) at ``level``.

    Parameters
    ----------
    element : str
    level : str
        The level's name as the chain names it (``C7-T1``); each part uses the mean of this level's tests where
        there are any, else the mean over all levels.
    tests : dict, optional
        :func:`failure_tests` (default: read from the shipped file).
    level_elements : collection of str
        The element names of the level: a part that the level carries as an element of its own
        (:data:`OWN_ELEMENTS`) is left out of the other elements' sums.
    """
    tests = failure_tests() if tests is None else tests
    parts = []
    for ligament, weight in FAILURE_GROUPS[element]:
        own = OWN_ELEMENTS.get(ligament)
        if own is not None and own != element and own in level_elements:
            continue
        forces = [f for lv, f in tests[ligament] if lv == level]
        where = level
        if not forces:
            forces, where = [f for _, f in tests[ligament]], ALL_LEVELS
        parts.append(TestedPart(ligament, weight, float(np.mean(forces)), len(forces), where))
    return FailureForce(element, level, sum(p.weight * p.mean_N for p in parts), tuple(parts))


def element_margins(columns: dict[str, np.ndarray], level_names: tuple[str, ...]) -> dict[str, dict[str, dict]]:
    """Per level and element: its peak force, when, the failure force of its level and the margin failure / peak.

    Parameters
    ----------
    columns : dict
        An impact history: ``t`` [s] and ``L{k}.{element}`` [N] (level ``k`` = ``level_names[k - 1]``).
    level_names : tuple of str

    Returns
    -------
    dict
        ``{level: {element: {...}}}``; a ligament element gets ``failure_N``, ``margin`` (None where it carried
        no force), ``failure_basis`` and ``failure_parts``; a disc element ``failure_N`` None and the note why.
    """
    tests = failure_tests()
    out: dict[str, dict[str, dict]] = {}
    for k, level in enumerate(level_names, 1):
        out[level] = {}
        present = [e for e in FAILURE_GROUPS if f"L{k}.{e}" in columns]
        for element in (*DISC_ELEMENTS, *FAILURE_GROUPS):
            key = f"L{k}.{element}"
            if key not in columns:
                continue
            i = int(np.argmax(columns[key]))
            peak = float(columns[key][i])
            entry = {"peak_N": peak, "time_s": float(columns["t"][i])}
            if element in DISC_ELEMENTS:
                entry.update(failure_N=None, margin=None, failure_basis=DISC_NOTE)
            else:
                limit = failure_force(element, level, tests, present)
                entry.update(failure_N=limit.force_N, margin=limit.force_N / peak if peak > 0.0 else None,
                             failure_basis=limit.basis(),
                             failure_parts=[vars(p) for p in limit.parts])
            out[level][element] = entry
    return out


def lowest_margin(margins: dict[str, dict[str, dict]]) -> dict | None:
    """The element with the smallest margin (level, element, margin, peak and failure force), None if none has one."""
    found = [(e["margin"], level, element, e) for level, elements in margins.items()
             for element, e in elements.items() if e.get("margin") is not None]
    if not found:
        return None
    margin, level, element, e = min(found, key=lambda item: item[0])
    return {"level": level, "element": element, "margin": margin, "peak_N": e["peak_N"], "failure_N": e["failure_N"]}
