"""sweep-report's axes name the unit of the quantity, not of the unit system."""

from __future__ import annotations

import pytest

from mjjoint.sweep.outputs import DIMENSIONS, OUTPUTS, output_unit
from mjjoint.sweep.report import _parameter_label


def test_every_output_has_a_dimension():
    assert set(DIMENSIONS) == set(OUTPUTS)


@pytest.mark.parametrize("p, units, label", [
    ({"name": "alpha", "op": "facet_angle"}, "lb-in-s", "alpha [deg]"),
    ({"name": "pll_A5", "path": "elements.posterior_longitudinal_ligament.constants[4]"}, "N-m-s",
     "pll_A5 (A5) [N·s/m²]"),
    ({"name": "k", "path": "elements[2].constants[1]"}, "lb-in-s", "k (A2) [lb/in]"),
    ({"name": "velocity", "path": "velocity.enabled"}, "lb-in-s", "velocity"),
])
def test_parameter_labels(p, units, label):
    assert _parameter_label(p, units) == label


def test_output_units():
    assert [output_unit(n, "lb-in-s") for n in ("peak_gamma_deg", "delta_x32", "min_F8", "max_branch_viol")] == \
        ["deg", "in", "lb", "channels"]
