"""The NBDL volunteers' axes: the shipped T1 pulse, read as an impact run reads it, moves T1 as the volunteers' T1
moved (mjjoint/data/neck/nbdl_8g/README.md, "Units, axes, transcription choices")."""

import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid

from mjjoint.impact.pulse import BaseMotion, read_pulse
from mjjoint.impact.volunteers import SEVERITIES, read_volunteers
from mjjoint.units import STANDARD_GRAVITY

RELATIVE_MM = 0.5
"""How closely the double integral of the volunteers' mean head acceleration minus T1's (the pulse) gives their mean
head displacement relative to T1 [mm] (measured 0.09-0.27 mm, x and z, at either severity; the source's own
displacements are the double integrals of its accelerations to 0.1-0.3 mm per volunteer, README.md)."""


@pytest.mark.parametrize("key", list(SEVERITIES))
@pytest.mark.parametrize(("axis", "column"), [("x", 0), ("z", 1)])
def test_the_pulse_as_read_moves_t1_the_way_the_volunteers_head_relative_to_t1_says(key, axis, column):
    """Head relative to T1 (the rated channel, the model's X and Z) against the double integral of the volunteers'
    mean head acceleration (the rated channel) minus T1's as the pulse reader maps the pulse's column into the
    model's axes (:class:`mjjoint.impact.pulse.BaseMotion`: X = ax, Z = -az). A pulse whose az had the source's
    superior-positive z instead of SAE's downward one is 24 mm (8 g) and 262 mm (15 g) off in z; a 15 g head
    displacement that subtracts T1's a second time (the source's is already relative to T1) 97 mm in x, 131 mm in z."""
    severity = SEVERITIES[key]
    volunteers = read_volunteers(severity.path)
    base = BaseMotion(read_pulse(severity.path / "pulse_t1_mean.csv"))
    t = volunteers.t[f"head_a{axis}_g"]
    assert np.array_equal(t, volunteers.t[f"head_{axis}_rel_t1_mm"]) and np.array_equal(t, base.pulse.t)
    t1 = np.array([base.acceleration(s)[column] for s in t])
    head = volunteers.curves[f"head_a{axis}_g"].mean(axis=1) * STANDARD_GRAVITY
    relative = cumulative_trapezoid(cumulative_trapezoid(head - t1, t, initial=0.0), t, initial=0.0) * 1e3
    measured = volunteers.curves[f"head_{axis}_rel_t1_mm"].mean(axis=1)
    assert np.ptp(measured) > 100.0  # the head moves on its neck: 0.1 m and more
    assert np.max(np.abs(relative - measured)) < RELATIVE_MM
