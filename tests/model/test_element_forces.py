"""Element forces along their lines (tension +, compression −) from reference results."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mjjoint import units
from mjjoint.model.element_forces import axial_forces
from mjjoint.model.joint import parse_joint
from mjjoint_reference import Loads, load_joint, solve_history
from tests.helpers import DATA


def _run(model: str):
    obj = units.joint_dict(json.loads((DATA / "c7t1_paper.json").read_text()), units.SI)
    obj["element_model"] = model
    raw = np.loadtxt(DATA / "loads_ramp.csv", delimiter=",", comments="#", skiprows=3)[:6]
    table = units.loads(raw, units.US, units.SI)
    return parse_joint(obj), solve_history(load_joint(obj), Loads.from_arrays(*table.T)).columns


@pytest.fixture(scope="module", params=["component", "axial"])
def run(request):
    return request.param, *_run(request.param)


def test_discs_push_and_ligaments_pull_at_the_start(run):
    model, joint, cols = run
    axial = axial_forces(cols, joint)
    for e in joint.elements:
        f, mag = axial[f"f{e.id}_axial"], cols[f"f{e.id}_mag"]
        assert np.all(np.abs(f) <= mag * (1 + 1e-12)), e.name
        if model == "axial":  # the force lies on the line
            np.testing.assert_allclose(np.abs(f), mag, rtol=1e-12, err_msg=e.name)
        assert np.all(f < 0.0) if e.kind == "compression" else f[0] > 0.0, e.name
    if model == "axial":  # every ligament starts at its 5 lb preload (section 5.1), in tension
        lig = [axial[f"f{e.id}_axial"][0] for e in joint.elements if e.kind == "tension"]
        np.testing.assert_allclose(lig, units.force(5.0, units.US, units.SI), rtol=1e-9)


def test_the_sign_follows_the_force_not_the_kind(run):
    _, joint, cols = run
    flipped = {**cols, **{f"f{e.id}_{c}": -cols[f"f{e.id}_{c}"] for e in joint.elements for c in "xy"}}
    a, b = axial_forces(cols, joint), axial_forces(flipped, joint)
    for name in a:
        np.testing.assert_array_equal(a[name], -b[name])
