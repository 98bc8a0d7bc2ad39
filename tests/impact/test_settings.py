"""Impact run settings (mjjoint/impact/run.py): today's results kept bit for bit, the stated-accuracy defaults."""

from pathlib import Path

import numpy as np

from mjjoint.engine.scene import Scene
from mjjoint.impact.pulse import read_pulse
from mjjoint.impact.report import NBDL_PULSE
from mjjoint.impact.run import run_impact
from mjjoint.resources import data_path, scene_path

#: The first 100 ms of the NBDL impact of assets/head_neck.xml at RK4 1e-5 s, every column, computed from main at
#: fa06589 (before the output rows were vectorised) with ``run_impact(scene, pulse, duration=0.1)``; ``_meta``:
#: steps, start residual, base tracking, start omega^2.
MAIN = Path(__file__).parent / "data" / "impact_rk4_1e-5_main.npz"


def test_today_s_settings_give_main_s_results_bit_for_bit():
    stored = np.load(MAIN)
    result = run_impact(Scene(str(scene_path("head_neck.xml"))), read_pulse(data_path(NBDL_PULSE)), duration=0.1)
    assert list(result.columns) == [k for k in stored.files if k != "_meta"]
    for name, values in result.columns.items():
        np.testing.assert_array_equal(values, stored[name], err_msg=name)
    steps, residual, tracking, omega2 = stored["_meta"]
    assert (result.steps, result.start_residual, result.base_tracking, result.start_omega2) == (
        steps, residual, tracking, omega2)
