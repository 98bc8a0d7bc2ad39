"""The shipped ligament corridors are what mjjoint/tools/ligament_corridors.py computes from the shipped curves."""

from __future__ import annotations

import numpy as np
import pytest

from mjjoint.tools.ligament_corridors import corridor_text, groups
from mjjoint.validation.arc_corridor import HIGH_RATE, QUASI_STATIC, corridor_path


def test_every_group_with_three_curves_has_its_file_at_each_rate():
    counts = {}
    for rate in (QUASI_STATIC, HIGH_RATE):
        todo = groups(rate)
        assert all(len(curves) >= 3 for curves in todo.values())
        assert all(corridor_path(*key, rate).is_file() for key in todo)
        counts[rate] = len(todo)
    shipped = sorted(corridor_path("x", "y").parent.glob("*.csv"))
    high = [p for p in shipped if p.stem.endswith("_high_rate")]
    assert (len(shipped) - len(high), len(high)) == (counts[QUASI_STATIC], counts[HIGH_RATE]) == (17, 21)


@pytest.mark.slow
def test_a_shipped_ligament_corridor_regenerates(tmp_path):
    """One corridor at each rate (the C7-T1 P.L.L., 4 curves each, a few seconds of ARCGen), to the file's 6
    significant digits."""
    pytest.importorskip("arcgen")
    from mjjoint.impact.volunteers import read_table

    key = ("posterior_longitudinal", "C7-T1")
    for rate in (QUASI_STATIC, HIGH_RATE):
        path = tmp_path / f"c_{rate}.csv"
        path.write_text(corridor_text(*key, groups(rate)[key], rate), encoding="utf-8")
        got, shipped = read_table(path, "got"), read_table(corridor_path(*key, rate), "shipped")
        assert list(got) == list(shipped)
        for name, values in got.items():
            scale = np.max(np.abs(shipped[name]))
            np.testing.assert_allclose(values, shipped[name], rtol=5e-6, atol=5e-6 * scale, err_msg=f"{rate} {name}")
