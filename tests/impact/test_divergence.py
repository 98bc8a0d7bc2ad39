"""An impact run that leaves physics stops as diverged (mjjoint.impact.run.divergence), angles stay continuous."""

import math

import numpy as np
import pytest

from mjjoint.impact.run import (
    DIVERGED_ACCELERATION_G,
    DIVERGED_HEAD_ROTATION_DEG,
    DIVERGED_ROTATION_DEG,
    _unwrap,
    divergence,
)


def _row(**changes) -> dict[str, float]:
    row = {"t": 0.1, "head_rot_deg": 40.0, "c0c2_rot_deg": -12.0, "head_ax": -150.0, "head_az": 30.0,
           "L1.rot_deg": 5.0, "L2.rot_deg": -3.0, "L1.F8": 200.0}
    row.update(changes)
    return row


def test_a_physical_row_is_not_diverged():
    assert divergence(_row()) is None
    assert divergence(_row(head_rot_deg=152.0, c0c2_rot_deg=120.0)) is None  # the paper chain's fold: sound


@pytest.mark.parametrize(("changes", "named"), [
    ({"L1.F8": math.nan}, "L1.F8"),
    ({"L2.rot_deg": -(DIVERGED_ROTATION_DEG + 0.1)}, "L2.rot_deg"),
    ({"c0c2_rot_deg": DIVERGED_HEAD_ROTATION_DEG + 0.1}, "c0c2_rot_deg"),
    ({"head_rot_deg": DIVERGED_HEAD_ROTATION_DEG + 0.1}, "head_rot_deg"),
    ({"head_ax": -(DIVERGED_ACCELERATION_G + 1.0) * 9.80665}, "acceleration"),
])
def test_a_row_past_a_stated_limit_is_diverged_and_says_why(changes, named):
    assert named in divergence(_row(**changes))


def test_unwrap_removes_whole_turns():
    previous = math.radians(178.0)
    wrapped = math.radians(-176.0)  # 184 deg, as atan2 gives it
    assert math.isclose(math.degrees(_unwrap(wrapped, previous)), 184.0)
    assert _unwrap(0.3, 0.1) == 0.3


@pytest.mark.slow
def test_the_physiological_run_stops_where_a_level_folds_and_keeps_the_rows_before():
    """The shipped physiological neck under the NBDL pulse: before this check it ran on to 40,000 g and 2995 deg
    levels (review of 2026-12-16); now it stops at the first row past the limits (measured: L1 at 108.5 ms)."""
    from mjjoint.engine.scene import Scene
    from mjjoint.impact.pulse import read_pulse
    from mjjoint.impact.report import NBDL_PULSE
    from mjjoint.impact.run import run_impact
    from mjjoint.resources import data_path, scene_path

    with pytest.warns(Warning):
        r = run_impact(Scene(str(scene_path("head_neck_physio.xml"))), read_pulse(data_path(NBDL_PULSE)),
                       duration=0.13)
    c = r.columns
    assert r.diverged and r.stopped_at is not None and 0.09 < r.stopped_at < 0.13 and "rot_deg" in r.stop_reason
    assert math.isclose(c["t"][-1], r.stopped_at - 0.0005)  # every row before it kept, the diverged one dropped
    levels = np.array([c[k] for k in c if k.endswith(".rot_deg") and k.startswith("L")])
    assert np.all(np.isfinite(levels)) and np.max(np.abs(levels)) <= DIVERGED_ROTATION_DEG
    assert np.max(np.abs(np.diff(c["head_rot_deg"]))) < 5.0  # no 360 deg jumps


def test_run_impact_refuses_a_negative_duration():
    from mjjoint.engine.scene import Scene
    from mjjoint.errors import InputError
    from mjjoint.impact.pulse import Pulse
    from mjjoint.impact.run import run_impact
    from mjjoint.resources import scene_path

    t = np.linspace(0.0, 0.002, 5)
    with pytest.raises(InputError, match="duration"):
        run_impact(Scene(str(scene_path("head_neck.xml"))), Pulse(t, 0 * t, 0 * t, 0 * t), duration=-1.0)
