"""The reference's unilateral facets: contact lost and regained, against the bilateral solve and the engine."""

from __future__ import annotations

import numpy as np
import pytest

from mjjoint.resources import data_path
from mjjoint.validation.segment import reference_unilateral, run_reference, segment_loads
from mjjoint_reference import InputError, Loads, load_joint
from mjjoint_reference.unilateral import solve_unilateral_history


@pytest.fixture(scope="module")
def joint():
    return load_joint(data_path("c7t1_physiological.json")).with_options(velocity_enabled=False)


def test_contact_is_lost_and_regained_and_the_return_is_the_neutral_state(joint):
    up, _ = segment_loads(joint.units, "flexion", "neutral")
    rows = np.vstack([up, up[-2::-1]])  # 0 -> 3.5 N m -> 0
    rows[:, 0] = np.arange(len(rows))
    h = solve_unilateral_history(joint, Loads.from_arrays(*rows.T))
    assert h.failure is None and len(h.gamma) == len(rows)
    is_open = np.array(h.open)
    assert not is_open[0] and is_open[len(up) - 1] and not is_open[-1]  # closed, lost, regained
    assert np.all(np.array(h.F8) >= 0.0) and np.all(np.array(h.F8)[is_open] == 0.0)
    assert h.gamma[-1] == pytest.approx(h.gamma[0], abs=1e-9)  # quasi-static, no velocity: path-independent


def test_unilateral_equals_bilateral_while_the_facet_pushes(joint):
    run = run_reference(joint, "flexion")
    rotation, is_open, failure = reference_unilateral(joint, run)
    assert failure is None and rotation.size == run.rotation.size
    closed = ~is_open
    pushing = run.facet_force >= 0.0
    assert np.array_equal(closed, pushing)  # it opens exactly where the bilateral facet would pull
    assert np.allclose(rotation[closed], run.rotation[closed], rtol=1e-9, atol=1e-12)
    assert np.all(rotation[is_open] > run.rotation[is_open])  # released facets: a softer joint


def test_extension_never_opens_and_velocity_is_refused(joint):
    run = run_reference(joint, "extension")
    rotation, is_open, _ = reference_unilateral(joint, run)
    assert not is_open.any() and np.allclose(rotation, run.rotation, rtol=1e-9)
    table, _ = segment_loads(joint.units, "flexion", "neutral")
    with pytest.raises(InputError, match="velocity"):
        solve_unilateral_history(joint.with_options(velocity_enabled=True), Loads.from_arrays(*table.T))
