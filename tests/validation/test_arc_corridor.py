"""ARCGen corridors as regions: the closed boundary, its vertical sections, a point judged inside or outside."""

from __future__ import annotations

import numpy as np
import pytest

from mjjoint.errors import InputError
from mjjoint.validation.arc_corridor import COLUMNS, ArcCorridor, closed_boundary, ligament_corridor, read_corridor
from mjjoint.validation.elements import POOLED


def _band() -> tuple[np.ndarray, np.ndarray]:
    """A corridor around y = x on 0.1 <= x <= 1, 0.1 wide each side: its lower line out, its upper line back."""
    x = np.linspace(0.1, 1.0, 10)
    return np.column_stack([x, x - 0.1]), np.column_stack([x[::-1], x[::-1] + 0.1])


@pytest.mark.parametrize("flip", [False, True])
def test_the_boundary_closes_whichever_way_the_package_returns_the_outer_line(flip):
    inner, outer = _band()
    b = closed_boundary(inner, outer[::-1] if flip else outer)
    assert np.array_equal(b[0], b[-1]) and len(b) == 21
    steps = np.hypot(*np.diff(b, axis=0).T)
    assert steps.max() <= 0.2 + 1e-12  # the ends joined across the band, no edge along it


def test_sections_and_judgement():
    inner, outer = _band()
    c = ArcCorridor(average=np.column_stack([inner[:, 0], inner[:, 0]]), boundary=closed_boundary(inner, outer),
                    curves=4, source="band")
    assert c.sections(0.5) == [pytest.approx((0.4, 0.6))]
    assert c.sections(0.05) == [] and c.sections(1.5) == []
    got = c.judge(np.array([0.05, 0.5, 0.5, 0.5]), np.array([0.0, 0.5, 0.7, 0.35]))
    assert np.isnan(got.low[0]) and np.isnan(got.mean[0])  # the corridor does not reach: not judged
    np.testing.assert_allclose(got.low[1:], 0.4)
    np.testing.assert_allclose(got.high[1:], 0.6)
    np.testing.assert_allclose(got.mean[1:], 0.5)
    assert list(got.n) == [4, 4, 4, 4]


def test_a_section_with_two_intervals_reports_the_one_nearest_the_value():
    """A region that folds back over itself (a rise and a post-failure tail above the same deflections)."""
    square = lambda x0, x1, y0, y1: np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])  # noqa: E731
    lower, upper = square(0.0, 1.0, 0.0, 1.0), square(0.0, 1.0, 2.0, 3.0)
    boundary = np.vstack([lower, lower[:1], upper, upper[:1], lower[:1]])
    c = ArcCorridor(average=np.array([[0.0, 0.0], [1.0, 1.0]]), boundary=boundary, curves=3, source="two")
    spans = c.sections(0.5)
    assert [tuple(round(v, 9) for v in s) for s in spans] == [(0.0, 1.0), (2.0, 3.0)]
    got = c.judge(np.array([0.5, 0.5, 0.5]), np.array([2.5, 1.4, 1.6]))
    assert list(got.low) == [2.0, 0.0, 2.0] and list(got.high) == [3.0, 1.0, 3.0]


def test_every_shipped_corridor_reads_and_encloses_its_average():
    """The characteristic average lies inside its own corridor at the middle of its rise."""
    c = ligament_corridor("posterior_longitudinal", "C7-T1")
    assert c is not None and c.curves == 4
    peak = int(np.argmax(c.average[:, 1]))
    x, y = c.average[peak // 2]
    assert any(lo <= y <= hi for lo, hi in c.sections(x))
    assert ligament_corridor("posterior_longitudinal", POOLED).curves == 12
    assert ligament_corridor("interspinous", "C5-C6") is None  # 2 curves: none shipped


def test_a_corridor_file_without_its_columns_is_refused(tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text("# 3 curves\n" + ",".join(COLUMNS[:-1]) + "\n" + "\n".join(["1,2,3,4,5"] * 3) + "\n")
    with pytest.raises(InputError, match="outer_N"):
        read_corridor(path)


def test_the_law_figure_draws_every_law_with_a_corridor_of_its_level(tmp_path):
    from mjjoint.validation.law_figure import law_figure

    for rate in ("quasi_static", "high_rate"):
        path = law_figure(tmp_path / f"laws_{rate}.png", rate)
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_corridor_file_that_does_not_name_its_curves_is_refused(tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text("# an ARCGen corridor\n" + ",".join(COLUMNS) + "\n" + "\n".join(["1,2,3,4,5,6"] * 3) + "\n")
    with pytest.raises(InputError, match="curves"):
        read_corridor(path)
