"""Ligament tests of Chapter III: Appendix C data, the pulse of Fig. 3.1, Eq 2.1 loops, MuJoCo machine."""

from __future__ import annotations

import argparse

import numpy as np
import pytest

from mjjoint.cli import ligament as ligament_command
from mjjoint.errors import InputError
from mjjoint.law.constants import TABLE_4_1
from mjjoint.law.tissue import TissueLaw
from mjjoint.ligament.machine import TestMachine, law_deviation, machine_record
from mjjoint.ligament.records import read_records
from mjjoint.ligament.tensile import Pulse, appendix_c, pulse_of, series, simulate
from tests.helpers import run_command


def test_appendix_c_table():
    table = appendix_c()
    assert len(table) == 80
    for n, row in TABLE_4_1.items():  # constants.py carries Δe, Δt, pre-stress of the Table 4.1 tests
        c = table[n]
        assert (c.peak_extension, c.rise_time, c.prestress) == pytest.approx(
            (row.peak_extension, row.rise_time, row.prestress), rel=1e-12)
        assert c.ligament == row.ligament
    assert table[175].initial_set == 0.142 and table[184].initial_set == 0.159
    assert table[165].peak_extension == 0.05  # OCR "0.50" read as 0.05 (see the note)
    assert "0.50" in table[165].note
    assert [t.test for t in series("17x")] == list(range(171, 180))
    with pytest.raises(InputError, match="specimen"):
        series("16X")


@pytest.mark.parametrize("rounding", [0.0, 0.1, 0.3])
def test_pulse_shape(rounding):
    p = Pulse(0.05, 0.05, rounding)
    t = np.linspace(-0.01, 0.11, 12001)
    x, v = p.deflection(t)
    assert x.min() == 0.0
    assert x.max() == pytest.approx(0.05 - p.rate * rounding * 0.05 / 2, rel=1e-12)
    # the velocity is the derivative of the deflection (away from the kinks)
    dxdt = np.gradient(x, t)
    smooth = np.abs(np.abs(t - 0.05) - rounding * 0.05) > 1e-4
    smooth &= (np.abs(t) > 1e-4) & (np.abs(t - 0.1) > 1e-4) & (np.abs(t - 0.05) > 1e-4)
    np.testing.assert_allclose(dxdt[smooth], v[smooth], atol=1e-9)
    if rounding:  # continuous slope across the apex blend
        tau = rounding * 0.05
        _, v_in = p.deflection([0.05 - tau - 1e-12, 0.05 + tau + 1e-12])
        np.testing.assert_allclose(v_in, [p.rate, -p.rate], rtol=1e-9)
    with pytest.raises(InputError, match="rounding"):
        Pulse(0.05, 0.05, 1.0)


def test_simulated_loop_is_the_law():
    law = TissueLaw(TABLE_4_1[175].constants, form="x_xdot")
    rec = simulate(law, pulse_of(175, 0.2), samples=201)
    np.testing.assert_array_equal(rec.F, law.force(rec.x, rec.xdot))
    # hysteresis (Fig. 4.1): samples k and n-1-k have equal deflection; loading carries more
    k = np.arange(1, rec.n // 2)
    np.testing.assert_allclose(rec.x[k], rec.x[rec.n - 1 - k], rtol=1e-12)
    assert np.all(rec.F[k] > rec.F[rec.n - 1 - k])
    assert rec.F[0] == pytest.approx(TABLE_4_1[175].constants[0])


@pytest.mark.parametrize("test", list(TABLE_4_1))
@pytest.mark.parametrize("form", ["x_xdot", "dissipative", "off"])
def test_mujoco_machine_matches_law_over_the_loop(test, form):
    law = TissueLaw(TABLE_4_1[test].constants, form=form)
    rec = simulate(law, pulse_of(test, 0.1), samples=401)
    mj = machine_record(law, rec, gauge_length=appendix_c()[test].initial_set)
    assert law_deviation(law, mj) <= 1e-9


@pytest.mark.parametrize("units", ["lb-in-s", "N-m-s"])
def test_mujoco_machine_slack_and_units(units):
    """Through the slack zone (x < x_s < 0) and back, in both unit systems."""
    law = TissueLaw(TABLE_4_1[173].constants, form="dissipative", slack=True).to_units(units)
    scale = 1.0 if units == "lb-in-s" else 0.0254
    x = np.linspace(-0.02, 0.06, 161) * scale
    v = np.sin(np.linspace(0, 6, 161)) * scale
    f, x_engine = TestMachine(law, 0.14 * scale).load(x, v)
    p = law.force(x, v)
    assert np.any(p == 0.0) and np.any(p > 0.0)
    assert np.max(np.abs(f - p)) <= 1e-9 * np.ptp(p)
    np.testing.assert_allclose(x_engine, x, rtol=0, atol=1e-15 * scale)


def test_machine_rejects_the_xdot_form():
    with pytest.raises(InputError, match="form"):
        TestMachine(TissueLaw(TABLE_4_1[173].constants, form="xdot"), 0.14)



def test_ligament_test_command(tmp_path, capsys):
    out = tmp_path / "tests.csv"
    assert run_command(["ligament-test", "173", "175", "--engine", "mujoco", "--rounding", "0.1", "--samples", "101",
                 "--xdot", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "MuJoCo vs law" in text and "FAIL" not in text
    recs = read_records(out)
    assert [r.test for r in recs] == ["173", "175"] and recs[0].xdot is not None
    assert (tmp_path / "tests.png").stat().st_size > 0
    assert out.read_text().splitlines()[:2] == ["# units: lb-in-s", "test,t,x,F,xdot"]


def test_ligament_test_command_series_and_units(tmp_path):
    out = tmp_path / "s.csv"
    assert run_command(["ligament-test", "--specimen", "18X", "--units", "SI", "--samples", "21", "--out", str(out),
                 "--png", str(tmp_path / "s.png")]) == 0
    recs = read_records(out)
    assert len(recs) == 8
    assert max(r.x.max() for r in recs) == pytest.approx(0.10 * 0.0254)


@pytest.mark.slow
def test_ligament_test_warns_beyond_the_tested_range(tmp_path, capsys):
    assert run_command(["ligament-test", "179", "184", "127", "--samples", "21", "--out", str(tmp_path / "w.csv")]) == 0
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 2  # 184 (0.05 in at 1 in/s) is within the tested range
    assert err[0].startswith("mjjoint: warning: test 179 (PLL) goes beyond the range")
    assert "peak deflection 0.1 in (tested 0–0.05 in)" in err[0] and "rate" not in err[0]
    assert "test 127" in err[1] and "rate 2 in/s (tested ≤ 1 in/s)" in err[1]
    run_command(["ligament-test", "179", "--constants", "1", "2", "3", "4", "5", "--samples", "21",
          "--out", str(tmp_path / "c.csv")])
    assert capsys.readouterr().err == ""  # the user's own constants: no known tested range


@pytest.mark.parametrize("argv, field", [
    (["--samples", "3"], "--samples"),
    (["--samples", "9"], "--samples"),
    (["--noise", "-1"], "--noise"),
    (["--noise", "nan"], "--noise"),
    (["--rounding", "1"], "rounding"),
    (["999"], "test"),
])
@pytest.mark.slow
def test_ligament_test_checks_options_before_any_output(tmp_path, capsys, argv, field):
    out = tmp_path / "x.csv"
    with pytest.raises(InputError) as info:
        run_command(["ligament-test", "184", *argv, "--out", str(out)])
    assert info.value.field == field
    assert capsys.readouterr().out == "" and not out.exists()


def test_ligament_test_form_default_and_equal_on_the_pulses():
    parser = argparse.ArgumentParser()
    ligament_command.add_parser(parser.add_subparsers())
    assert parser.parse_args(["ligament-test", "--out", "x.csv"]).form == "dissipative"
    for row in appendix_c().values():  # every pulse has x ≥ 0, where max(x, 0)·ẋ = x·ẋ
        if row.ligament:
            for rounding in (0.0, 0.2):
                pulse = pulse_of(row.test, rounding)
                c = TABLE_4_1[row.test].constants if row.test in TABLE_4_1 else (1.0, 2e3, 1e4, -1e5, 300.0)
                a, b = (simulate(TissueLaw(c, form=f), pulse, samples=101) for f in ("dissipative", "x_xdot"))
                assert a.x.min() >= 0.0
                np.testing.assert_array_equal(a.F, b.F)
