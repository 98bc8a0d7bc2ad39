"""Validation figures: a model law that leaves the axes says so and its off-branch part is shaded; a segment solve
that stopped early is marked where it stopped."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import numpy as np
from matplotlib.figure import Figure

from mjjoint.validation.corridor import Corridor
from mjjoint.validation.elements import ElementTest
from mjjoint.validation.report import _element_model, _mark_stop


def _test_of(model: np.ndarray, branch_end: float) -> ElementTest:
    at = np.linspace(0.5e-3, 5e-3, 10)
    data = 20.0 * at / at[-1]
    corridor = Corridor(at, np.full(10, 3), 0.8 * data, 1.2 * data, data, 0.1 * data, ("a", "b", "c"),
                        np.vstack([0.8 * data, data, 1.2 * data]))
    return ElementTest("posterior_arch_ligaments", ("ligamentum_flavum",), corridor, model,
                       [("a", at, data)], at <= branch_end, branch_end)


def test_an_off_branch_law_is_shaded_dashed_and_its_fall_noted():
    at = np.linspace(0.5e-3, 5e-3, 10)
    model = np.where(at <= 2.5e-3, 60.0 * at / 2.5e-3, 60.0 - 4e6 * (at - 2.5e-3))  # rises to 60 N, then -10000 N
    ax = Figure().subplots()
    _element_model(ax, _test_of(model, 2.5e-3))
    lo, hi = ax.get_ylim()
    assert hi >= 60.0  # the rising branch (3x the data) is on the axes
    assert lo > -10000.0  # the fall is not allowed to flatten the data ...
    notes = [t.get_text() for t in ax.texts]
    assert any("off the axes" in n and "-9940 N at 5.00 mm" in n for n in notes), notes  # ... and said to leave
    labels = [line.get_label() for line in ax.lines]
    assert any("off its rising branch" in label for label in labels)
    spans = [p for p in ax.patches if "past the branch" in p.get_label()]
    assert len(spans) == 1 and "2.5 mm" in spans[0].get_label()


def test_a_law_on_its_branch_stays_on_the_axes_without_a_note():
    at = np.linspace(0.5e-3, 5e-3, 10)
    ax = Figure().subplots()
    _element_model(ax, _test_of(25.0 * at / at[-1], 1.0))
    assert ax.get_ylim()[1] >= 25.0
    assert not ax.texts and not any("past the branch" in p.get_label() for p in ax.patches)


def test_a_solve_that_stopped_early_is_marked():
    ax = Figure().subplots()
    _mark_stop(ax, 1.25, 0.8, "step 14: Newton did not converge")
    (label,) = [line.get_label() for line in ax.lines]
    assert label.startswith("reference stopped at 1.25 N m: step 14")
    assert [p.get_label() for p in ax.patches] == ["not computed"]
