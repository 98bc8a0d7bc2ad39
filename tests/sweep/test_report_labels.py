"""sweep-report's axes: readable words and the unit of the quantity (not of the unit system); points coloured by
another swept parameter."""

from __future__ import annotations

import pytest

from mjjoint.sweep.outputs import DIMENSIONS, OUTPUTS, output_unit
from mjjoint.sweep.report import _parameter_label


def test_every_output_has_a_dimension():
    assert set(DIMENSIONS) == set(OUTPUTS)


@pytest.mark.parametrize("p, units, label", [
    ({"name": "alpha", "op": "facet_angle"}, "lb-in-s", "facet angle α [deg]"),
    ({"name": "pll_A5", "path": "elements.posterior_longitudinal_ligament.constants[4]"}, "N-m-s",
     "posterior longitudinal ligament: A5 [N·s/m²]"),
    ({"name": "k", "path": "elements[2].constants[1]"}, "lb-in-s", "element 2: A2 [lb/in]"),
    ({"name": "velocity", "path": "velocity.enabled"}, "lb-in-s", "velocity term"),
    ({"name": "ligament_constants", "op": "table_4_1_constants"}, "lb-in-s",
     "ligament constants (Table 4.1 tests, A.L.L./P.L.L.)"),
    ({"name": "my_knob", "path": "something.else"}, "lb-in-s", "my knob"),
])
def test_parameter_labels(p, units, label):
    assert _parameter_label(p, units) == label


def test_output_units():
    assert [output_unit(n, "lb-in-s") for n in ("peak_gamma_deg", "delta_x32", "min_F8", "max_branch_viol")] == \
        ["deg", "in", "lb", "channels"]


def test_output_labels_are_words_with_units():
    from mjjoint.sweep.report import output_label

    assert output_label("peak_gamma_deg", "lb-in-s") == "peak rotation γ of C7 (flexion +) [deg]"
    assert output_label("min_F8", "N-m-s") == "smallest facet force F8 (< 0: pulls) [N]"


def test_each_panel_is_coloured_by_another_parameter():
    """A 3 x 2 grid: the panel of alpha coloured by the velocity flag (a legend entry per value, lines joining the
    cases that differ in alpha alone), the panel of the flag coloured by alpha."""
    import matplotlib

    matplotlib.use("Agg")
    import numpy as np
    from matplotlib.figure import Figure

    from mjjoint.sweep.report import _response_panel

    params = [{"name": "alpha", "op": "facet_angle", "base": -22.0},
              {"name": "velocity", "path": "velocity.enabled", "base": False}]
    alphas, flags = [-15.0, -22.0, -30.0] * 2, [False] * 3 + [True] * 3
    cols = {"param.alpha": alphas, "param.velocity": flags, "role": ["base"] + ["grid"] * 5}
    y = np.array(alphas) * 0.01 + np.array(flags) * 0.1
    fig = Figure()
    left, right = fig.subplots(1, 2)
    _response_panel(left, cols, params, params[0], list(range(6)), y, "lb-in-s")
    _response_panel(right, cols, params, params[1], list(range(6)), y, "lb-in-s")
    legend = left.get_legend()
    assert legend.get_title().get_text() == "colour: velocity term"
    assert [t.get_text() for t in legend.get_texts()] == ["off", "on", "base case"]
    joined = [line for line in left.lines if line.get_linestyle() == "-" and len(line.get_xdata()) == 3]
    assert len(joined) == 2  # one line per velocity value
    colours = {tuple(c) for c in left.collections[0].get_facecolors()}
    assert len(colours) == 2
    assert right.get_legend().get_title().get_text() == "colour: facet angle α [deg]"
    assert [t.get_text() for t in right.get_xticklabels()] == ["off", "on"]
