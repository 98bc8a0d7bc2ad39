"""Signed element forces (tension +, compression −) from a reference result."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mjjoint import units
from mjjoint.model.element_forces import signed_forces
from mjjoint.model.joint import parse_joint
from mjjoint_reference import Loads, load_joint, solve_history
from tests.helpers import DATA


@pytest.fixture(scope="module")
def run():
    obj = units.joint_dict(json.loads((DATA / "c7t1_paper.json").read_text()), units.SI)
    raw = np.loadtxt(DATA / "loads_ramp.csv", delimiter=",", comments="#", skiprows=3)[:6]
    table = units.loads(raw, units.US, units.SI)
    return parse_joint(obj), solve_history(load_joint(obj), Loads.from_arrays(*table.T)).columns


def test_discs_push_and_ligaments_pull_at_the_start(run):
    joint, cols = run
    signed = signed_forces(cols, joint)
    for e in joint.elements:
        f = signed[f"f{e.id}_signed"]
        np.testing.assert_allclose(np.abs(f), cols[f"f{e.id}_mag"], rtol=1e-15)
        if e.kind == "compression":
            assert np.all(f < 0.0), e.name
        else:  # every ligament starts at its 5 lb preload (section 5.1), in tension
            assert f[0] == pytest.approx(units.force(5.0, units.US, units.SI), rel=1e-9), e.name


def test_the_sign_follows_the_force_not_the_kind(run):
    joint, cols = run
    flipped = {**cols, **{f"f{e.id}_{c}": -cols[f"f{e.id}_{c}"] for e in joint.elements for c in "xy"}}
    a, b = signed_forces(cols, joint), signed_forces(flipped, joint)
    for name in a:
        np.testing.assert_array_equal(a[name], -b[name])
