"""The ligament test machine runs the law through failure in MuJoCo (the compiled plugin's second law kind) and
reads what the law module computes, the damage carried from sample to sample (MODEL.md §18)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mjjoint.law.failure import FailureLaw
from mjjoint.ligament.machine import TestMachine, failure_forces, failure_pulls
from tests.helpers import DATA, run_cli

LAWS = json.loads((DATA / "validation" / "mattucci_ligaments" / "failure_laws.json").read_text(encoding="utf-8"))
GAUGE = 0.02
"""Clamp-to-grip length at zero deflection [m]."""


@pytest.mark.parametrize("ligament, duration", [("interspinous", 0.05), ("posterior_longitudinal", 10.0),
                                                 ("capsular", 1.0)])
def test_the_machine_reads_the_law_through_failure_unloading_and_reloading(ligament, duration):
    """Within 1e-12 of the peak force on every sample (measured ≤ 1.3e-15; in 0.05 s the interspinous ligament at up to
    84 /s, its rate factor 1.93); once failed, unloaded and reloaded, it carries g(x_max) of its intact force."""
    law = FailureLaw.from_fields(LAWS["laws"][ligament]["C7-T1"])
    _, x, v = failure_pulls(law, duration)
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


def test_the_machine_reads_a_toe_that_starts_with_a_slope():
    """The compiled law's toe ``k0 x + (k - k0) x^2/(2 x_t)`` (the C7-T1 interspinous ligament's, fitted with its
    initial slope): the engine's force at small deflections is k0 x, not the zero-slope toe's k x^2/(2 x_t)."""
    law = FailureLaw.from_fields(LAWS["laws"]["interspinous"]["C7-T1"])
    assert law.toe_stiffness > 0.0
    x = np.linspace(0.0, law.toe_end, 41)
    force, _ = TestMachine(law, GAUGE).load(x, 0.0)
    k, k0, x_t = law.stiffness, law.toe_stiffness, law.toe_end
    expected = k0 * x + (k - k0) * x ** 2 / (2.0 * x_t)
    np.testing.assert_allclose(force, expected, rtol=1e-12, atol=1e-12 * law.failure_force)
    assert force[1] > 2.0 * k * x[1] ** 2 / (2.0 * x_t)


def test_a_new_run_starts_intact():
    """The damage state lives in the mjData's plugin state: a fresh machine (or mj_resetData) starts undamaged."""
    law = FailureLaw.from_fields(LAWS["laws"]["capsular"]["C7-T1"])
    _, x, v = failure_pulls(law, 1.0, 401)
    first, _ = TestMachine(law, GAUGE).load(x, v)
    second, _ = TestMachine(law, GAUGE).load(x, v)
    assert np.array_equal(first, second)


def test_the_command_runs_the_law_through_failure_in_mujoco(tmp_path, capsys):
    out = tmp_path / "pull.csv"
    assert run_cli(["ligament-test", "--failure-law", "interspinous:C7-T1", "--duration", "0.05", "--engine", "mujoco",
                    "--units", "SI", "--out", out]) == 0
    printed = capsys.readouterr().out
    assert "MuJoCo vs law" in printed and "(ok" in printed
    rows = np.loadtxt(out, delimiter=",", skiprows=2)
    law = FailureLaw.from_fields(LAWS["laws"]["interspinous"]["C7-T1"])
    assert rows[:, 2].max() == pytest.approx(1.6 * law.failure_deflection, rel=1e-12)
    assert (tmp_path / "pull.png").is_file()


@pytest.mark.parametrize("argv, field", [
    (["--failure-law", "interspinus"], "--failure-law"),
    (["--failure-law", "capsular:C9-C10"], "--failure-law"),
    (["--failure-law", "capsular", "184"], "--failure-law"),
    (["--failure-law", "capsular", "--duration", "0"], "--duration"),
])
def test_the_command_refuses_a_bad_failure_test_naming_the_option(tmp_path, capsys, argv, field):
    assert run_cli(["ligament-test", *argv, "--out", tmp_path / "x.csv"]) == 2
    assert f"field '{field}'" in capsys.readouterr().err
