"""The section 5.1 solution of the default joint beside Tables 5.1/5.2 (``mjjoint paper-tables``)."""

from __future__ import annotations

from mjjoint.paper.numbers import SECTION_5_1_LOADS_LB_IN, InitialTable
from mjjoint.resources import data_path
from mjjoint_reference import Loads, load_joint, solve_history

#: Relative agreement asked of the reconstruction (issue 2): 0.5 %.
BOUND = 5e-3


def section_5_1_values(joint_file: str) -> dict[str, float]:
    """F3, F4, F8, M2 of the section 5.1 state (lb, in·lb) solved by the reference's Newton solver."""
    joint = load_joint(data_path(joint_file))
    loads = Loads.from_arrays([0.0], *([v] for v in SECTION_5_1_LOADS_LB_IN), units=joint.units)
    cols = solve_history(joint, loads, "full").columns
    ids = {e.name: e.id for e in joint.elements}
    return {"F3": float(cols[f"f{ids['disc_anterior']}_mag"][0]),
            "F4": float(cols[f"f{ids['disc_posterior']}_mag"][0]),
            "F8": float(cols["F8"][0]), "M2": float(cols["M2"][0])}


def table_rows(values: dict[str, float], table: InitialTable) -> list[tuple[str, float, float, float]]:
    """``(quantity, model, table, relative error)``; M2 is compared in magnitude."""
    rows = []
    for q in ("F3", "F4", "F8", "M2"):
        printed = getattr(table, q)
        model = values[q]
        if q == "M2":
            rel = (abs(model) - abs(printed)) / abs(printed)
        else:
            rel = (model - printed) / printed
        rows.append((q, model, printed, rel))
    return rows
