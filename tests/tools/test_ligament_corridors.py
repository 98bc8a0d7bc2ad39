"""The shipped ligament corridors are what mjjoint/tools/ligament_corridors.py computes from the shipped curves."""

from __future__ import annotations

import numpy as np
import pytest

from mjjoint.tools.ligament_corridors import corridor_text, groups
from mjjoint.validation.arc_corridor import corridor_path


def test_every_group_with_three_curves_has_its_file():
    todo = groups()
    assert all(len(curves) >= 3 for curves in todo.values())
    assert all(corridor_path(*key).is_file() for key in todo)
    shipped = sorted(corridor_path("x", "y").parent.glob("*.csv"))
    assert len(shipped) == len(todo) == 17


@pytest.mark.slow
def test_a_shipped_ligament_corridor_regenerates(tmp_path):
    """One corridor (the C7-T1 P.L.L., 4 curves, a few seconds of ARCGen), to the file's 6 significant digits."""
    pytest.importorskip("arcgen")
    from mjjoint.impact.volunteers import read_table

    key = ("posterior_longitudinal", "C7-T1")
    path = tmp_path / "c.csv"
    path.write_text(corridor_text(*key, groups()[key]), encoding="utf-8")
    got, shipped = read_table(path, "got"), read_table(corridor_path(*key), "shipped")
    assert list(got) == list(shipped)
    for name, values in got.items():
        scale = np.max(np.abs(shipped[name]))
        np.testing.assert_allclose(values, shipped[name], rtol=5e-6, atol=5e-6 * scale, err_msg=name)
