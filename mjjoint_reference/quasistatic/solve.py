"""The reference's entry point for a joint's quasi-static history: the paper's bilateral facet, or one-sided
facets whose contact is lost and regained (``facet_contact``, MODEL.md §11)."""

from __future__ import annotations

from ..formats.io import Loads
from ..joint.joint import Joint
from ..joint.model import SolverModel
from .history import SOLVERS, History, solve_bilateral
from .unilateral import solve_unilateral

__all__ = ["solve_history"]


def solve_history(joint: Joint, loads: Loads, solver: str = "full", *, model: SolverModel | None = None,
                  progress=None) -> History:
    """Solve every load step of ``loads`` (row 0 = the static initial state).

    Parameters
    ----------
    joint : Joint
    loads : Loads
    solver : {"full", "reduced"}
        The 31-unknown Newton solver or the reduced six-unknown formulation
        (:func:`.history.solve_bilateral`). A joint with ``facet_contact = "unilateral"`` is solved by
        :func:`.unilateral.solve_unilateral` whatever the solver (its closed steps by the reduced
        formulation; ``history.solver == "unilateral"``).
    model : SolverModel, optional
        A prepared model of ``joint`` for ``loads`` row 0 (reuse across solvers and sweeps).
    progress : callable, optional
        Called with the number of finished steps.

    Returns
    -------
    History
        A failed step stops the run: ``history.failure`` says where and why, and the
        steps computed so far are kept.
    """
    if solver not in SOLVERS:
        raise ValueError(f"solver must be one of {SOLVERS}, got {solver!r}")
    if joint.facet_contact == "unilateral":
        return solve_unilateral(joint, loads, model=model, progress=progress)
    return solve_bilateral(joint, loads, solver, model=model, progress=progress)
