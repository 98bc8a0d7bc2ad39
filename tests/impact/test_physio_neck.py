"""Impact runs on the physiological per-level neck (assets/head_neck_physio.xml, docs/CHAIN.md §9)."""

import numpy as np
import pytest

from mjjoint.engine.scene import Scene
from mjjoint.impact.pulse import Pulse
from mjjoint.impact.run import run_impact
from mjjoint.resources import scene_path


@pytest.mark.slow
def test_driven_base_agrees_with_dalembert_forces_on_the_physiological_neck():
    """The cross-check of tests/impact/test_head_neck.py on the second scene: T1 moved, or T1 held and −m a(t)."""
    t = np.linspace(0.0, 0.03, 61)
    ramp = np.clip(t / 0.02, 0.0, 1.0)
    pulse = Pulse(t, -10 * 9.80665 * ramp, 3 * 9.80665 * ramp, np.zeros_like(t))
    out = {drive: run_impact(Scene(str(scene_path("head_neck_physio.xml"))), pulse, drive=drive).columns
           for drive in ("base", "inertial")}
    a, b = out["base"], out["inertial"]
    assert a["T1_x"][-1] < -0.02 and abs(b["T1_x"][-1]) < 1e-8
    # the run moves the head: measured 0.44°, 374 N (0.93°, 349 N with the discs before issue 24)
    assert np.max(np.abs(a["head_rot_deg"])) > 0.3 and np.max(np.abs(a["L1.F8"])) > 100.0
    for key, bound in (("head_rot_deg", 1e-6), ("c0c2_rot_deg", 1e-6), ("L1.rot_deg", 1e-6), ("L6.rot_deg", 1e-6),
                       ("head_x_rel_T1", 1e-9), ("L1.F8", 1e-4)):  # measured 1.5e-8°, 8.3e-8°, 1.2e-8°, 3.2e-5 N
        assert np.max(np.abs(a[key] - b[key])) < bound, key
