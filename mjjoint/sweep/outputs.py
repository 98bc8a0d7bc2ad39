"""Named summary quantities of a sweep case, computed from its result columns (MODEL.md §11).

Every output is a function of the case's history table, vectorised over cases: the columns are
arrays of shape ``(B, K)`` (B cases, K load rows), in the units of the base joint. Angles in
degrees, lengths and forces in the joint's units (``lb-in-s``: in, lb).

========================= =============================================================
``peak_gamma_deg``         γ of largest magnitude over the history (signed)
``final_gamma_deg``        γ at the last load row
``delta_x23``, ``delta_x32`` motion of the contact point on each facet, last − first row
``peak_F8``, ``min_F8``    largest and smallest facet force (F8 < 0: the facet pulls)
``peak_disc_force``        largest force magnitude of a compression element
``peak_ligament_force``    largest force magnitude of a tension element
``min_ligament_margin``    smallest distance (deflection units) of a ligament law deflection
                           below the upper end of its law's rising branch (MODEL.md §5c);
                           negative: the ligament left the branch
``max_branch_viol``        most law channels off their rising branch at one row
========================= =============================================================
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from mjjoint.errors import InputError

__all__ = ["DIMENSIONS", "OUTPUTS", "CaseTable", "check_history_name", "history_kind", "is_result_column",
           "output_unit", "summarise"]


@dataclass(frozen=True)
class CaseTable:
    """History columns of B cases and what the outputs need to read them.

    Attributes
    ----------
    cols : dict
        Result-column name → array (B, K).
    elements : sequence of (int, str)
        ``(id, kind)`` of every element (shared by the cases).
    component : bool
        Component model (columns ``del{j}_x``, ``del{j}_y``) or axial (``del{j}``).
    branch_hi : dict
        Element id → upper end of its law's rising branch per case, shape (B,).
    """

    cols: dict
    elements: Sequence[tuple[int, str]]
    component: bool
    branch_hi: dict


def _peak(v):
    idx = np.argmax(np.abs(v), axis=-1)
    return np.take_along_axis(v, idx[:, None], axis=-1)[:, 0]


def _force_peak(kind: str) -> Callable[[CaseTable], np.ndarray]:
    def peak(t: CaseTable) -> np.ndarray:
        mags = [t.cols[f"f{j}_mag"].max(axis=-1) for j, k in t.elements if k == kind]
        return np.max(mags, axis=0) if mags else np.full(len(t.cols["gamma_deg"]), np.nan)
    return peak


def _margin(t: CaseTable) -> np.ndarray:
    margins = []
    for j, kind in t.elements:
        if kind != "tension":
            continue
        for name in ((f"del{j}_x", f"del{j}_y") if t.component else (f"del{j}",)):
            margins.append((t.branch_hi[j][:, None] - t.cols[name]).min(axis=-1))
    return np.min(margins, axis=0) if margins else np.full(len(t.cols["gamma_deg"]), np.nan)


OUTPUTS: dict[str, Callable[[CaseTable], np.ndarray]] = {
    "peak_gamma_deg": lambda t: _peak(t.cols["gamma_deg"]),
    "final_gamma_deg": lambda t: t.cols["gamma_deg"][:, -1],
    "delta_x23": lambda t: t.cols["x23"][:, -1] - t.cols["x23"][:, 0],
    "delta_x32": lambda t: t.cols["x32"][:, -1] - t.cols["x32"][:, 0],
    "peak_F8": lambda t: t.cols["F8"].max(axis=-1),
    "min_F8": lambda t: t.cols["F8"].min(axis=-1),
    "peak_disc_force": _force_peak("compression"),
    "peak_ligament_force": _force_peak("tension"),
    "min_ligament_margin": _margin,
    "max_branch_viol": lambda t: t.cols["n_branch_viol"].max(axis=-1),
}
"""Output name → function of a :class:`CaseTable` giving one value per case."""


#: Each output's dimension: ``"deg"``, ``"length"``, ``"force"`` or ``"count"`` (:func:`output_unit`).
DIMENSIONS: dict[str, str] = {"peak_gamma_deg": "deg", "final_gamma_deg": "deg", "delta_x23": "length",
                              "delta_x32": "length", "peak_F8": "force", "min_F8": "force",
                              "peak_disc_force": "force", "peak_ligament_force": "force",
                              "min_ligament_margin": "length", "max_branch_viol": "count"}


def output_unit(name: str, units: str) -> str:
    """The unit of output ``name`` in the unit system ``units`` (``"deg"``, ``"in"``, ``"lb"``, ``"m"``,
    ``"N"``, or ``"channels"`` for a count).

    Examples
    --------
    >>> output_unit("delta_x23", "lb-in-s"), output_unit("peak_F8", "N-m-s"), output_unit("final_gamma_deg", "N-m-s")
    ('in', 'N', 'deg')
    """
    kind = DIMENSIONS[name]
    if kind in ("deg",):
        return "deg"
    if kind == "count":
        return "channels"
    lb_in = units == "lb-in-s"
    return ("in" if lb_in else "m") if kind == "length" else ("lb" if lb_in else "N")


def summarise(table: CaseTable, names: Sequence[str]) -> dict[str, np.ndarray]:
    """The named outputs of every case of ``table``, shape (B,) each."""
    return {name: np.asarray(OUTPUTS[name](table), dtype=float) for name in names}


_HISTORY = re.compile(r"^(t|gamma|gamma_deg|x23|y23|x32|y32|F8|F12|F22|M2|C_x|C_y|f8_x|f8_y|"
                      r"f\d+_(x|y|mag)|del\d+(_x|_y)?|P\d+(_x|_y)?)$")


def history_kind(name: str) -> str:
    """The dimension of a result column: ``time``, ``angle``, ``length``, ``force`` or ``moment``."""
    if name == "t":
        return "time"
    if name.startswith("gamma"):
        return "angle"
    if name == "M2":
        return "moment"
    if name in ("x23", "y23", "x32", "y32", "C_x", "C_y") or name.startswith("del"):
        return "length"
    return "force"


def is_result_column(name: str) -> bool:
    """Whether ``name`` is a result column a sweep can keep whole (and convert between units)."""
    return bool(_HISTORY.match(name))


def check_history_name(name: object, field: str) -> str:
    """Raise unless ``name`` is a result column a sweep can keep whole."""
    if not isinstance(name, str) or not is_result_column(name):
        raise InputError(field, "result-column names such as gamma_deg, x23, F8, f6_mag, del6_x", name)
    return name
