"""paper-study's figures and claims in either unit system (``--units``): what is shown is converted."""

from __future__ import annotations

import numpy as np
import pytest

from mjjoint.paper.study import in_units

LBF, INCH = 4.4482216152605, 0.0254


def test_shown_columns_convert_and_the_rest_stay():
    cols = {"t": np.array([0.0, 0.002]), "F13": np.array([1.0, 2.0]), "M3": np.array([8.0, 9.0]),
            "x23": np.array([-0.1, -0.2]), "gamma_deg": np.array([0.0, 0.5]), "growth_rate": np.array([0.0, 12.0]),
            "damping_min_eig": np.array([-9.94, 1.0])}
    si = in_units(cols, "lb-in-s", "N-m-s")
    assert si["F13"] == pytest.approx(cols["F13"] * LBF) and si["M3"] == pytest.approx(cols["M3"] * LBF * INCH)
    assert si["x23"] == pytest.approx(cols["x23"] * INCH)
    assert si["damping_min_eig"][0] == pytest.approx(-9.94 * LBF / INCH)  # ≈ -1741 N s/m
    for same in ("t", "gamma_deg", "growth_rate"):
        assert si[same] is cols[same]
    back = in_units(si, "N-m-s", "lb-in-s")
    for name in cols:
        np.testing.assert_allclose(back[name], cols[name], rtol=1e-15)
