"""The quasi-static engine where Newton does not converge: the other side's Jacobian, then continuation in the load.

``data/c3c4_level.json``: the C3-C4 level of the per-level neck (``assets/head_neck_physio.json`` as cut out by
``mjjoint segment-test``, its calibration record left out), kept here so that the case stays what it was when the
neck is rebuilt. In extension at 0.125 N m steps under the protocol's 50 N it shears by about half a millimetre
from 0.125 to 0.25 N m: at 0.125 N m every element's shear component is slack or on its ramp (the anterior disc's
1.8e-5 m against its ramp's end 1.9e-5 m), at 0.25 N m the discs carry it on their cubic. Newton on the positions from
the last state aims past the elements' kinks and its backtracking stalls at them (docs/MODEL.md §9).
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from mjjoint import units as unit_conversion
from mjjoint.engine import quasistatic
from mjjoint.engine.load_table import load_scene
from mjjoint.model.joint import parse_joint
from mjjoint.scene.build import write_scene
from mjjoint.scene.configure import Options
from mjjoint.validation.segment import moment_grid, run_engine, run_reference
from mjjoint_reference import parse_joint as reference_joint

LEVEL = Path(__file__).parent / "data" / "c3c4_level.json"


@pytest.fixture(scope="module")
def level(tmp_path_factory):
    """The level's joint and its scene."""
    joint = json.loads(LEVEL.read_text(encoding="utf-8"))
    path = str(tmp_path_factory.mktemp("c3c4") / "c3c4.xml")
    run = run_reference(reference_joint(joint), "extension", moments=moment_grid((0.5,)))
    row0 = unit_conversion.loads(run.loads[:1], run.units, unit_conversion.SI)[0, 1:]
    write_scene(joint, path, tuple(float(v) for v in row0))
    return joint, path


def _runs(level, moments, step):
    """The reference's extension run on the moment grid, and the engine's columns on its rows."""
    joint, path = level
    run = run_reference(reference_joint(joint), "extension", moments=moment_grid(moments, step))
    loads = unit_conversion.loads(run.loads, run.units, unit_conversion.SI)
    scene = load_scene(path, loads, options=_options(joint))
    return run, quasistatic.solve_history(scene, loads).columns


def _options(joint):
    return replace(Options.of(parse_joint(joint)), velocity_enabled=False)


def test_newton_alone_stalls_where_the_level_shears_and_says_where(level, monkeypatch):
    """Without the other side's Jacobian and the continuation, the step to 0.25 N m does not converge; the history
    keeps its rows and says which."""
    monkeypatch.setattr(quasistatic._Problem, "_other_side", lambda self, *args: args[-1])
    monkeypatch.setattr(quasistatic, "CONTINUATION_HALVINGS", 0)
    run, columns = _runs(level, (0.5,), 0.125)
    assert run.reached == 5 and run.failure is None  # the reference converges at every step
    assert columns["converged"].tolist() == [1.0, 1.0, 0.0, 1.0, 1.0]
    assert columns["residual_inf"][2] > 1e-3  # measured 6.7e-3 after 40 iterations
    assert np.all(np.isfinite(columns["gamma"]))


def test_the_other_sides_jacobian_takes_the_step_past_the_kinks(level, monkeypatch):
    monkeypatch.setattr(quasistatic, "CONTINUATION_HALVINGS", 0)  # the kinks' Jacobians alone
    run, columns = _runs(level, (0.5,), 0.125)
    assert np.all(columns["converged"] == 1.0) and columns["iterations"][2] > 40  # the direct attempt, then this
    agreement = run_engine(level[1], run, _options(level[0]))
    assert agreement.max_rel_gamma <= 1e-6  # measured 1e-14
    assert abs(agreement.rotation[2] - run.rotation[2]) < 1e-9 and run.rotation[2] - run.rotation[1] > 0.5  # deg


def test_a_step_too_large_for_newton_is_continued_in_the_load(level, monkeypatch):
    """3.5 N m in one step: the other side's Jacobian alone does not get there (measured: scaled residual 0.18);
    the halved increments do."""
    monkeypatch.setattr(quasistatic, "CONTINUATION_HALVINGS", 0)
    run, columns = _runs(level, (3.5,), 3.5)
    assert run.reached == 2 and columns["converged"].tolist() == [1.0, 0.0]
    monkeypatch.undo()
    run, columns = _runs(level, (3.5,), 3.5)
    assert columns["converged"].tolist() == [1.0, 1.0]
    assert run_engine(level[1], run, _options(level[0])).max_rel_gamma <= 1e-6  # measured 2.8e-15


def test_a_kink_at_the_solution_is_passed_with_the_other_sides_jacobian(tmp_path, monkeypatch):
    """``data/c7t1_pll_level.json``: C7-T1 of the same neck with its P.L.L. on its law through failure
    (``python -m mjjoint.tools.neck_failure``'s ``pll``), in extension in 1/48 N m steps. At 53/48 N m the solution
    has the anterior disc's y component just past its slack point: Newton stalls with the component 3.7e-10 m from
    it (scaled residual 2.75e-4), the continuation in the load as well; the other side's Jacobian passes it."""
    joint = json.loads((Path(__file__).parent / "data" / "c7t1_pll_level.json").read_text(encoding="utf-8"))
    path = str(tmp_path / "c7t1.xml")
    run = run_reference(reference_joint(joint), "extension", moments=moment_grid((54 / 48,), 1 / 48))
    loads = unit_conversion.loads(run.loads, run.units, unit_conversion.SI)
    write_scene(joint, path, tuple(float(v) for v in loads[0, 1:]))

    def engine():
        scene = load_scene(path, loads, options=_options(joint))
        return quasistatic.solve_history(scene, loads).columns

    assert run.reached == 55 and np.all(engine()["converged"] == 1.0)
    assert run_engine(path, run, _options(joint)).max_rel_gamma <= 1e-6  # measured 1e-14
    monkeypatch.setattr(quasistatic._Problem, "_other_side", lambda self, *args: args[-1])
    columns = engine()
    assert np.flatnonzero(columns["converged"] == 0.0)[0] == 53 and columns["residual_inf"][53] > 1e-4
