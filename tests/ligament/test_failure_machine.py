"""The ligament test machine runs the law through failure in MuJoCo (the compiled plugin's second law kind) and
reads what the law module computes, the damage carried from sample to sample (MODEL.md §18)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mjjoint.law.failure import FailureLaw
from mjjoint.ligament.machine import TestMachine, failure_forces
from tests.helpers import DATA

LAWS = json.loads((DATA / "validation" / "mattucci_ligaments" / "failure_laws.json").read_text(encoding="utf-8"))
GAUGE = 0.02
"""Clamp-to-grip length at zero deflection [m]."""


def pulls(law: FailureLaw, duration: float, samples: int = 2001) -> tuple[np.ndarray, np.ndarray]:
    """Deflection and its exact rate: to 1.6 x_f, back to 0.3 x_f, again to 1.3 x_f and back to 0 (a cosine
    between the turning points)."""
    turns = np.array([0.0, 1.6, 0.3, 1.3, 0.0]) * law.failure_deflection
    s = np.linspace(0.0, len(turns) - 1.0, samples)
    k = np.minimum(s.astype(int), len(turns) - 2)
    phase = s - k
    a, b = turns[k], turns[k + 1]
    x = a + (b - a) * 0.5 * (1.0 - np.cos(np.pi * phase))
    v = (b - a) * 0.5 * np.pi * np.sin(np.pi * phase) * (len(turns) - 1.0) / duration
    return x, v


@pytest.mark.parametrize("ligament, duration", [("interspinous", 0.05), ("posterior_longitudinal", 10.0),
                                                 ("capsular", 1.0)])
def test_the_machine_reads_the_law_through_failure_unloading_and_reloading(ligament, duration):
    """Within 1e-12 of the peak force on every sample (measured ≤ 1.3e-15; in 0.05 s the interspinous ligament at up to
    84 /s, its rate factor 1.93); once failed, unloaded and reloaded, it carries g(x_max) of its intact force."""
    law = FailureLaw.from_fields(LAWS["laws"][ligament]["C7-T1"])
    x, v = pulls(law, duration)
    machine = TestMachine(law, GAUGE)
    force, x_engine = machine.load(x, v)
    expected = failure_forces(law, x, v, GAUGE)
    assert np.max(np.abs(x_engine - x)) <= 1e-12 * law.failure_deflection
    assert np.max(np.abs(force - expected)) <= 1e-12 * np.max(np.abs(expected))
    reload = np.flatnonzero(np.arange(x.size) > np.argmax(x))
    g = float(law.damage(1.6 * law.failure_deflection)[0])
    quasi_static = law.intact(x[reload])[0]  # the intact ligament's force there
    rate = law.rate(v[reload] / GAUGE)[0]
    assert np.allclose(force[reload], g * rate * quasi_static, rtol=1e-9, atol=1e-9 * law.failure_force)
    assert g < 0.97


def test_a_new_run_starts_intact():
    """The damage state lives in the mjData's plugin state: a fresh machine (or mj_resetData) starts undamaged."""
    law = FailureLaw.from_fields(LAWS["laws"]["capsular"]["C7-T1"])
    x, v = pulls(law, 1.0, 401)
    first, _ = TestMachine(law, GAUGE).load(x, v)
    second, _ = TestMachine(law, GAUGE).load(x, v)
    assert np.array_equal(first, second)
