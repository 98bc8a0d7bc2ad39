"""The quasi-static engine's continuation in the load where Newton from the last state does not converge.

``data/c3c4_level.json``: the C3-C4 level of the per-level neck (``assets/head_neck_physio.json`` as cut out by
``mjjoint segment-test``, its calibration record left out), kept here so that the case stays what it was when the
neck is rebuilt. In extension at 0.125 N m steps under the protocol's 50 N it shears by about half a millimetre
from 0.125 to 0.25 N m: at 0.125 N m every element's shear component is slack or on its ramp (the anterior disc's
1.8e-5 m against its ramp's end 1.9e-5 m), at 0.25 N m the discs carry it on their cubic. Newton on the positions from
the last state overshoots there and its backtracking creeps (docs/MODEL.md §9).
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
    """The level's joint, its scene and the reference's extension run to 0.5 N m in 0.125 N m steps."""
    joint = json.loads(LEVEL.read_text(encoding="utf-8"))
    run = run_reference(reference_joint(joint), "extension", moments=moment_grid((0.5,)))
    path = str(tmp_path_factory.mktemp("c3c4") / "c3c4.xml")
    row0 = unit_conversion.loads(run.loads[:1], run.units, unit_conversion.SI)[0, 1:]
    write_scene(joint, path, tuple(float(v) for v in row0))
    return joint, path, run


def _engine(joint, path, run):
    loads = unit_conversion.loads(run.loads, run.units, unit_conversion.SI)
    scene = load_scene(path, loads, options=replace(Options.of(parse_joint(joint)), velocity_enabled=False))
    return quasistatic.solve_history(scene, loads).columns


def test_newton_alone_stalls_where_the_level_shears_and_says_where(level, monkeypatch):
    """Without the continuation the step to 0.25 N m does not converge; the history keeps its rows and says which."""
    joint, path, run = level
    monkeypatch.setattr(quasistatic, "CONTINUATION_HALVINGS", 0)
    columns = _engine(joint, path, run)
    assert run.reached == 5 and run.failure is None  # the reference converges at every step
    assert columns["converged"].tolist() == [1.0, 1.0, 0.0, 1.0, 1.0]
    assert columns["iterations"][2] == 40 and columns["residual_inf"][2] > 1e-3  # measured 6.7e-3
    assert np.all(np.isfinite(columns["gamma"]))


def test_the_continued_step_converges_to_the_references_solution(level):
    joint, path, run = level
    columns = _engine(joint, path, run)
    assert np.all(columns["converged"] == 1.0)
    assert columns["iterations"][2] > 40  # the direct attempt, then the halved increments
    agreement = run_engine(path, run, replace(Options.of(parse_joint(joint)), velocity_enabled=False))
    assert agreement.max_rel_gamma <= 1e-6  # measured 1e-14
    assert abs(agreement.rotation[2] - run.rotation[2]) < 1e-9 and run.rotation[2] - run.rotation[1] > 0.5  # deg
