"""Element tests: each ligament law pulled over the deflections of its ligament data.

A joint element is matched to data by its name (:data:`ELEMENT_DATA`): the paper's posterior-arch group
(element 7, "flavum, interspinous, supraspinous", MODEL.md §1) is compared with the sum, specimen by
specimen, of the ligamentum flavum and interspinous curves of the same C7–T1 specimen (no supraspinous
data are public). Elements without data (the disc's point loads) are listed as not tested.

The law is Eq 2.1's static part, ``P(x, 0)`` with the joint's slack setting, read at the data's
deflections measured from the law's own zero (x = 0: the reference of the joint's law; the data's zero:
the test's unloaded length). Corridors: :mod:`.corridor` at :data:`STEP_MM` steps over the deflections
at least :data:`MIN_SPECIMENS` specimens reach, C7–T1 curves not flagged as left out of the source's
average.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mjjoint import units as unit_conversion
from mjjoint.law.tissue import TissueLaw
from mjjoint.validation.corridor import Corridor, corridor, monotone_envelope, sample_curve
from mjjoint.validation.data import LigamentCurve

LEVEL = "C7-T1"
POOLED = "pooled"
"""The ``level`` of :func:`data_curves` that takes every level's curves (each specimen and level one curve)."""
STEP_MM = 0.25
MIN_SPECIMENS = 3
ELEMENT_DATA: dict[str, tuple[str, ...]] = {
    "anterior_longitudinal_ligament": ("anterior_longitudinal",),
    "posterior_longitudinal_ligament": ("posterior_longitudinal",),
    "posterior_arch_ligaments": ("ligamentum_flavum", "interspinous"),
    "ligamentum_flavum": ("ligamentum_flavum",),
    "interspinous_ligament": ("interspinous",),
    "capsular_ligaments": ("capsular",),
}
"""Joint element name → the ligament data sets whose per-specimen sum it is compared with."""
SIDES: dict[str, int] = {"capsular_ligaments": 2}
"""Elements that stand for the left and the right ligament of a planar (sagittal) model: the element's force is the
sum of both sides' at the same deflection (each side the tested ligament's law), so it is judged as its force over
this number against one side's data (docs/CHAIN.md §9)."""


def data_curves(curves: list[LigamentCurve], ligaments: tuple[str, ...],
                level: str = LEVEL) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """``(label, x [m], F [N])`` per specimen at ``level`` (default :data:`LEVEL`; :data:`POOLED`: every level, one
    curve per specimen and level, labelled with its level): one data set, or the per-specimen sum of several.

    A sum exists where every part of the same specimen (and side) has a curve not flagged; it is sampled
    at the parts' deflections up to the shortest part's end.
    """
    usable = [c for c in curves if (level == POOLED or c.level == level) and not c.excluded]
    keys = sorted({(c.specimen, c.side, c.level) for c in usable if c.ligament == ligaments[0]})
    out = []
    for spec, side, lv in keys:
        parts = [next((c for c in usable if c.ligament == lig and c.specimen == spec and c.level == lv
                       and (c.side == side or len(ligaments) > 1)), None) for lig in ligaments]
        label = f"{spec}{side}" if level != POOLED else f"{spec}{side} {lv}"
        if any(p is None for p in parts):
            continue
        if len(parts) == 1:
            out.append((label, parts[0].deflection, parts[0].force))
            continue
        ends = [monotone_envelope(p.deflection, p.force)[0][-1] for p in parts]
        x = np.unique(np.concatenate([p.deflection for p in parts]))
        x = x[(x >= 0.0) & (x <= min(ends))]
        y = np.sum([sample_curve(p.deflection, p.force, x) for p in parts], axis=0)
        out.append((spec if level != POOLED else label, x, y))
    return out


def grid_for(curves: list[tuple[str, np.ndarray, np.ndarray]]) -> np.ndarray:
    """Deflections [m] every :data:`STEP_MM` up to the end that :data:`MIN_SPECIMENS` specimens reach."""
    ends = sorted((monotone_envelope(x, y)[0][-1] for _, x, y in curves), reverse=True)
    if len(ends) < MIN_SPECIMENS:
        return np.array([])
    top = ends[MIN_SPECIMENS - 1]
    n = int(np.floor(top * 1e3 / STEP_MM + 1e-9))
    return np.arange(1, n + 1) * STEP_MM * 1e-3


@dataclass(frozen=True)
class ElementTest:
    """One element's law against its data's corridor (SI: m, N)."""

    element: str
    ligaments: tuple[str, ...]
    corridor: Corridor
    model_force: np.ndarray
    curves: list[tuple[str, np.ndarray, np.ndarray]]
    on_branch: np.ndarray
    """Whether each corridor deflection lies on the law's rising branch (MODEL.md §5c; with the slack rule, below
    its upper end): where it does not, the law's value is its fitted cubic falling past its peak (or, slack rule
    off, before its trough), no model of the ligament."""
    branch_hi: float
    """The rising branch's upper end x_hi [m] (from the law's zero)."""

    @property
    def inside(self) -> np.ndarray:
        """Within the corridor and on the rising branch."""
        return self.on_branch & (self.model_force >= self.corridor.low) & (self.model_force <= self.corridor.high)


def element_test(name: str, constants, kind: str, slack: bool, units: str,
                 curves: list[LigamentCurve], level: str = LEVEL) -> ElementTest | None:
    """The element test of one joint element against ``level``'s curves (default :data:`LEVEL`), or None if no
    data match its name or fewer than :data:`MIN_SPECIMENS` specimens give no corridor."""
    ligaments = ELEMENT_DATA.get(name)
    if ligaments is None:
        return None
    data = data_curves(curves, ligaments, level)
    grid = grid_for(data)
    if grid.size == 0:
        return None
    law = TissueLaw(tuple(constants), kind=kind, form="off", slack=slack, units=units, name=name)
    x = unit_conversion.length(grid, unit_conversion.SI, units)
    force = np.asarray(unit_conversion.force(np.asarray(law.force(np.asarray(x))), units, unit_conversion.SI))
    force = force / SIDES.get(name, 1)
    hi = float(unit_conversion.length(law.branch.hi, units, unit_conversion.SI))
    # with the slack rule, below the branch the law is the rule's (zero, or the disc type's rising ramp), not the
    # cubic: off branch is past its upper end only (as the range checks judge it, MODEL.md §5c)
    on_branch = np.asarray(x) <= law.branch.hi if slack else law.in_branch(np.asarray(x))
    return ElementTest(name, ligaments, corridor(data, grid, MIN_SPECIMENS), force, data,
                       np.asarray(on_branch, dtype=bool), hi)
