"""The reference's continuation in the load (mjjoint_reference/quasistatic/history.py, MODEL.md §9): a load step that
Newton's method does not take directly is reached through its midpoints, and the state it reaches is the step's
own equilibrium, the one a finer load path reaches directly."""

from __future__ import annotations

import json
import warnings

import numpy as np

from mjjoint.resources import scene_path
from mjjoint.validation.levels import level_joint
from mjjoint.validation.segment import moment_grid, segment_loads
from mjjoint_reference import Loads, parse_joint, solve_history

PHYSIO = json.loads(scene_path("head_neck_physio.json").read_text(encoding="utf-8"))


def _level(description: dict, name: str, **options):
    k = [level["name"] for level in description["levels"]].index(name)
    return parse_joint(level_joint(description, k)).with_options(facet_contact="bilateral", **options)


def _extension(joint, step_nm: float):
    """The segment protocol's extension to 0.5 N m (50 N preload, from the neutral state) in ``step_nm`` steps."""
    table, _ = segment_loads(joint.units, "extension", "neutral", 50.0, moment_grid((0.5,), step_nm))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return table, solve_history(joint, Loads.from_arrays(*table.T, units=joint.units), solver="full")


def _continued(history) -> list[int]:
    return [e["step"] for e in history.convergence_log() if "continued in the load" in e["reason"]]


def test_a_step_newton_does_not_take_is_continued_to_the_equilibrium_a_finer_path_reaches():
    """The shipped neck's C3-C4 (its P.L.L. on its law through failure, docs/CHAIN.md §9) in extension: its first
    0.125 N m step from the slack P.L.L. is not taken by Newton's method (40 iterations); continued, it is, and every
    state of the 0.125 N m history is the 1/48 N m history's at the same moment (which Newton takes directly) to the
    solver's tolerance."""
    joint = _level(PHYSIO, "C3-C4", velocity_enabled=False)
    coarse_table, coarse = _extension(joint, 0.125)
    fine_table, fine = _extension(joint, 1 / 48)
    assert coarse.ok and fine.ok
    assert _continued(coarse) == [1] and _continued(fine) == []
    lay = coarse.model.layout
    for k, row in enumerate(coarse_table):
        i = int(np.flatnonzero(np.isclose(fine_table[:, 3], row[3], rtol=0, atol=1e-12))[0])
        a, b = coarse.steps[k].z, fine.steps[i].z
        assert np.max(np.abs(a - b) / (np.abs(b) + 1e-9)) < 1e-8, k
        assert abs(a[lay.GAMMA] - b[lay.GAMMA]) < 1e-12


def test_steps_newton_takes_are_solved_as_before_and_a_rate_term_is_never_continued():
    """The shipped neck's C5-C6 extension (its P.L.L. on its law too): no step is continued (every state as the
    direct solve's)."""
    joint = _level(PHYSIO, "C5-C6", velocity_enabled=False)
    _, history = _extension(joint, 0.125)
    assert history.ok and _continued(history) == []


def test_a_step_with_the_rate_term_is_not_continued_and_the_failure_is_reported():
    """With the velocity term on, a step's equations hold its duration (the implicit rate): the continuation, which
    solves the quasi-static law's, is not tried, and the step that fails is reported as before."""
    joint = _level(PHYSIO, "C3-C4", velocity_enabled=True)
    _, history = _extension(joint, 0.125)
    assert joint.law_form != "off" and _continued(history) == []
    assert history.failure is not None and history.failure.step == 1
