"""Least-squares fit of Eq 2.1 (Chapter IV): round trips, velocity estimate, identifiability, bad data, CLI."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest
from scipy.signal import savgol_filter

from mjjoint import cli
from mjjoint.errors import InputError
from mjjoint.law.constants import TABLE_4_1
from mjjoint.law.tissue import TissueLaw
from mjjoint.ligament.fit import (
    DEFAULT_FIT_FORM,
    ForceBounds,
    IdentifiabilityWarning,
    MixedLigamentWarning,
    estimate_velocity,
    fit_law,
    fit_records,
    ligament_of,
    yield_check,
)
from mjjoint.ligament.records import Record, RecordFileError, read_records, write_records
from mjjoint.ligament.tensile import Pulse, appendix_c, simulate
from mjjoint.resources import scene_path
from mjjoint.scene import params
from mjjoint.scene.export import export_joint
from mjjoint.scene.load import load_model
from tests.helpers import run_command

RATES = (0.5, 1.0)  # in/s, the paper's (Appendix C)
CASES = [(n, r) for n in TABLE_4_1 for r in RATES]
ROUNDING = 0.1  # rounded apex, half-width 10 % of the rise time


def _record(test, rate, *, noise=0.0, xdot=True, rounding=ROUNDING):
    row = TABLE_4_1[test]
    law = TissueLaw(row.constants, form="x_xdot")
    rec = simulate(law, Pulse(row.peak_extension, row.peak_extension / rate, rounding), noise=noise,
                   seed=test, test=test)
    return rec if xdot else Record(rec.test, rec.t, rec.x, rec.F)


def _quiet_fit(records, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("error", IdentifiabilityWarning)
        return fit_records(records, **kw)


@pytest.mark.parametrize("xdot", [True, False], ids=["xdot", "estimated"])
@pytest.mark.parametrize("test, rate", CASES)
def test_noisy_round_trip_within_three_standard_errors(test, rate, xdot):
    fit = _quiet_fit([_record(test, rate, noise=0.01, xdot=xdot)]).pooled
    z = (np.array(fit.constants) - TABLE_4_1[test].constants) / np.array(fit.stderr)
    assert np.all(np.abs(z) < 3.0), z
    assert fit.r2 > 0.99 and fit.rank == 5


@pytest.mark.parametrize("noise", [0.0, 0.01, 0.1])
@pytest.mark.parametrize("test", [173, 184])
def test_estimated_velocity_window_is_the_same_in_both_unit_systems(test, noise):
    """The window search solves each candidate in the column-scaled design, as the fit does, and breaks ties
    (residuals equal to WINDOW_TIE) toward the smaller window: the records in lb-in-s and in N-m-s choose the same
    window, and the constants agree after conversion."""
    rec = _record(test, 1.0, noise=noise, xdot=False)
    si = Record(rec.test, rec.t, rec.x * 0.0254, rec.F * 4.4482216152605)
    us_fit = fit_records([rec]).pooled
    si_fit = fit_records([si], units="N-m-s").pooled
    assert us_fit.velocity == si_fit.velocity and us_fit.velocity.startswith("estimate (window ")
    converted = TissueLaw(us_fit.constants, form=us_fit.form).to_units("N-m-s").constants
    np.testing.assert_allclose(si_fit.constants, converted, rtol=1e-9)


@pytest.mark.parametrize("test, rate", CASES)
def test_noiseless_round_trip_with_xdot(test, rate):
    fit = _quiet_fit([_record(test, rate)]).pooled
    np.testing.assert_allclose(fit.constants, TABLE_4_1[test].constants, rtol=1e-8)
    assert fit.velocity == "xdot column" and fit.rms < 1e-9


@pytest.mark.parametrize("rounding, v_rms, v_max, a_err", [
    (0.0, 3e-2, 0.41, 5e-3),   # sharp apex: the estimate cannot follow the corner
    (0.1, 2e-3, 0.03, 7e-4),
    (0.2, 1e-3, 0.015, 4e-4),
])
@pytest.mark.slow
def test_noiseless_round_trip_with_estimated_velocity(rounding, v_rms, v_max, a_err):
    """Error of the velocity estimate (401 samples per loop) and what it does to the constants.

    Measured (all Table 4.1 tests, both rates): velocity error RMS / max relative to the rate
    2.8e-2 / 0.40 (sharp apex), 1.7e-3 / 2.3e-2 (rounding 0.1), 8.3e-4 / 1.1e-2 (rounding 0.2),
    all of it within half a window of the pulse's corners; largest relative constant error
    3.6e-3, 4.7e-4, 2.4e-4.
    """
    for test, rate in CASES:
        rec = _record(test, rate, xdot=False, rounding=rounding)
        report = _quiet_fit([rec])
        fit = report.pooled
        assert fit.velocity == "estimate (window 5)"
        truth = _record(test, rate, rounding=rounding).xdot
        err = (report.velocities[rec.test] - truth) / rate
        assert np.sqrt(np.mean(err ** 2)) < v_rms and np.max(np.abs(err)) < v_max
        rel = np.abs(np.array(fit.constants) / TABLE_4_1[test].constants - 1.0)
        assert rel.max() < a_err


def test_estimate_is_savitzky_golay():
    t = np.linspace(0.0, 0.1, 201)
    x = np.sin(40 * t) + t ** 3
    for w in (5, 9, 31):
        ref = savgol_filter(x, w, 2, deriv=1, delta=t[1] - t[0], mode="interp")
        np.testing.assert_allclose(estimate_velocity(t, x, w), ref, rtol=0, atol=1e-9 * np.abs(ref).max())
    # unequal spacing: exact for a quadratic
    tu = np.sort(np.random.default_rng(3).uniform(0, 1, 60))
    np.testing.assert_allclose(estimate_velocity(tu, 2 + 3 * tu - 4 * tu ** 2, 7), 3 - 8 * tu, atol=1e-9)


def test_pooled_fit_over_two_rates():
    law = TissueLaw(TABLE_4_1[185].constants, form="x_xdot")
    recs = [simulate(law, Pulse(0.05, 0.05 / r, ROUNDING), test=f"r{r}") for r in RATES]
    report = _quiet_fit(recs)
    np.testing.assert_allclose(report.pooled.constants, TABLE_4_1[185].constants, rtol=1e-8)
    assert list(report.per_test) == ["r0.5", "r1.0"] and report.pooled.label == "pooled"


@pytest.mark.parametrize("xdot", [True, False])
def test_loading_ramp_cannot_identify_a5(xdot):
    rec = _record(175, 1.0, noise=0.01, rounding=0.0)
    keep = rec.t < 0.05  # loading only: x·ẋ = r·x never changes sign
    ramp = Record("ramp", rec.t[keep], rec.x[keep], rec.F[keep], rec.xdot[keep] if xdot else None)
    with pytest.warns(IdentifiabilityWarning, match=r"A2, A5 are not identifiable") as caught:
        fit = fit_records([ramp]).pooled
    assert "x·ẋ" in str(caught[0].message) and "xdot" in str(caught[0].message)
    assert fit.rank == 4 and not fit.identifiable
    assert np.isinf(fit.stderr[4]) and np.isinf(fit.stderr[1])


def test_law_and_yield_check():
    fit = _quiet_fit([_record(175, 1.0)]).pooled
    br = TissueLaw(TABLE_4_1[175].constants).branch
    assert (fit.branch.lo, fit.branch.hi) == pytest.approx((br.lo, br.hi), rel=1e-8)
    assert fit.branch_covers_data
    pll = yield_check(fit, "PLL")  # 94.6 lb at ≈ 0.0506 in: just past the 0.05 in tested
    assert pll.x == pytest.approx(0.0506, abs=2e-4) and pll.within_yield_range and not pll.within_data
    assert float(fit.law().elastic(pll.x)[0]) == pytest.approx(94.6)
    over = yield_check(_quiet_fit([_record(173, 0.5)]).pooled, "ALL")
    assert over.x == pytest.approx(0.0583, abs=1e-3)
    with pytest.raises(InputError, match="ligament"):
        yield_check(fit, "disc")


def _rec(**cols):
    base = {"t": np.linspace(0, 1, 12), "x": np.linspace(0, 0.05, 12), "F": np.linspace(1, 9, 12)}
    base.update(cols)
    return Record("7", base["t"], base["x"], base["F"], base.get("xdot"))


@pytest.mark.parametrize("record, column, text", [
    (_rec(x=np.r_[np.linspace(0, 0.05, 11), np.nan]), "x", "finite"),
    (_rec(F=np.r_[np.nan, np.ones(11)]), "F", "finite"),
    (_rec(xdot=np.r_[np.ones(11), np.inf]), "xdot", "finite"),
    (_rec(t=np.r_[np.linspace(0, 1, 11), 1.0]), "t", "increasing"),
    (_rec(t=np.r_[0.5, np.linspace(0, 1, 11)]), "t", "increasing"),
    (Record("7", np.arange(6.0), np.arange(6.0), np.arange(6.0)), "t", "at least 10 samples"),
    (_rec(x=np.full(12, 0.02)), "x", "varies"),
    (_rec(xdot=np.ones(5)), "xdot", "samples"),
])
def test_bad_records_name_the_column(record, column, text):
    with pytest.raises(InputError, match=text) as info:
        fit_records([record])
    assert info.value.field == column


@pytest.mark.parametrize("content, column", [
    ("test,t,x\n1,0,0\n", "F"),
    ("test,t,x,F\n1,0,0,abc\n", "F"),
    ("test,t,x,F\n,0,0,1\n", "test"),
    ("test,t,x,F\n", "t"),
])
def test_bad_csv_names_the_column(tmp_path, content, column):
    path = tmp_path / "bad.csv"
    path.write_text(content)
    with pytest.raises(RecordFileError) as info:
        read_records(path)
    assert info.value.field == column and str(info.value).startswith(f"{path}: field '{column}'")


def test_missing_column_message(tmp_path):
    path = tmp_path / "f_miss.csv"
    path.write_text("test,t,F\n1,0,0\n")
    with pytest.raises(RecordFileError) as info:
        read_records(path)
    assert info.value.field == "x"
    assert str(info.value) == f"{path}: field 'x': expected a header with the columns test,t,x,F[,xdot]; got test,t,F"


def test_file_errors_give_the_file_line_and_plain_numbers(tmp_path):
    rec = _record(184, 1.0)
    path = tmp_path / "t184.csv"
    write_records([rec], path)
    lines = path.read_text().splitlines()
    lines[61] = "184,0.001,0.001,3.0"  # sample 60 goes back in time
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(RecordFileError, match=r"t184\.csv: field 't': expected strictly increasing") as info:
        read_records(path)
    assert str(info.value).endswith(f"got {rec.t[59]:.6g} then 0.001 at samples 59, 60 (lines 61, 62)")
    assert "np." not in str(info.value) and info.value.source == str(path)
    flat = tmp_path / "flat.csv"
    write_records([Record("7", np.linspace(0, 1, 12), np.full(12, 0.01), np.ones(12))], flat)
    with pytest.raises(RecordFileError) as info:
        read_records(flat)
    assert str(info.value).endswith("got constant 0.01") and info.value.field == "x"


def test_close_times_are_told_apart():
    t = np.r_[np.linspace(0, 1, 11), 1.0 - 1e-9]
    with pytest.raises(InputError, match=r"got 1 then 0\.999999999 at samples 10, 11$"):
        fit_records([_rec(t=t)])


def test_missing_file_is_an_input_error(tmp_path, capsys):
    missing = tmp_path / "nope.csv"
    with pytest.raises(RecordFileError, match="expected a readable CSV file of ligament test records") as info:
        read_records(missing)
    assert info.value.field == "(file)" and str(info.value).startswith(f"{missing}: ")
    assert cli.main(["fit", str(missing)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"mjjoint: error: {missing}: field '(file)'") and "Errno" not in err



@pytest.fixture
def data_csv(tmp_path):
    path = tmp_path / "data.csv"
    write_records([_record(n, appendix_c()[n].rate, noise=0.01) for n in (173, 175)], path, xdot=True)
    return path


@pytest.mark.slow
def test_fit_command_json(data_csv, capsys):
    assert run_command(["fit", str(data_csv), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) == {"units", "A", "A_units", "stderr", "rms", "r2", "per_test"}
    assert out["units"] == "lb-in-s" and len(out["A"]) == 5 and len(out["stderr"]) == 5
    assert out["A_units"] == ["lb", "lb/in", "lb/in²", "lb/in³", "lb·s/in²"]
    assert set(out["per_test"]) == {"173", "175"}
    assert set(out["per_test"]["173"]) == {"units", "A", "A_units", "stderr", "rms", "r2"}
    assert (data_csv.parent / "data_fit.png").stat().st_size > 0


@pytest.mark.slow
def test_fit_command_text_and_si(tmp_path, capsys):
    rec = _record(184, 1.0)
    si = Record(rec.test, rec.t, rec.x * 0.0254, rec.F * 4.4482216152605, rec.xdot * 0.0254)
    write_records([si], tmp_path / "si.csv", xdot=True)
    assert run_command(["fit", str(tmp_path / "si.csv"), "--units", "SI", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    law_si = TissueLaw(TABLE_4_1[184].constants, form="x_xdot").to_units("N-m-s")
    np.testing.assert_allclose(out["A"], law_si.constants, rtol=1e-8)
    assert run_command(["fit", str(tmp_path / "si.csv"), "--units", "SI"]) == 0
    text = capsys.readouterr().out
    assert "rising branch" in text and "PLL" not in text
    # the yield line in the fit's own units: 138 lb = 613.9 N; Chapter III's 0.05–0.07 in = 0.00127–0.001778 m
    assert "Table 3.3 ALL yield load 613.9 N: " in text and "Chapter III's 0.00127–0.001778 m" in text
    assert " lb" not in text and " in " not in text and " in," not in text


@pytest.mark.slow
def test_fit_command_writes_the_scene(data_csv, tmp_path, capsys):
    scene = scene_path("c7t1.xml")
    new = tmp_path / "new.xml"
    assert run_command(["fit", str(data_csv), "--json", "--scene", str(scene), "--out", str(new),
                 "--element", "posterior_longitudinal_ligament"]) == 0
    a = json.loads(capsys.readouterr().out)["A"]
    old_m, new_m = load_model(scene), load_model(new)
    t = new_m.tendon("elem6").id
    want = TissueLaw(a, form="x_xdot").to_units("N-m-s").constants
    np.testing.assert_allclose(new_m.tendon_user[t, params.U["A1"]:params.U["A5"] + 1], want, rtol=1e-14)
    others = [i for i in params.element_tendons(old_m) if i != t]
    np.testing.assert_array_equal(new_m.tendon_user[others, 2:7], old_m.tendon_user[others, 2:7])
    assert export_joint(new_m)["calibration"]["fitted_on"] == [f"mjjoint fit {data_csv.name} for "
                                                               "posterior_longitudinal_ligament"]


@pytest.mark.slow
def test_a_refit_scene_records_its_data_after_the_data_it_was_built_with(data_csv, tmp_path, capsys):
    """The physiological scene was built on Mattucci and Nightingale data; a refit of one element adds its data."""
    scene, new = scene_path("c7t1_physio.xml"), tmp_path / "refit.xml"
    built_with = export_joint(load_model(scene))["calibration"]["fitted_on"]
    assert "mattucci_anterior_longitudinal" in built_with
    assert run_command(["fit", str(data_csv), "--scene", str(scene), "--out", str(new), "--element", "6"]) == 0
    assert f"fitted_on += 'mjjoint fit {data_csv.name} for posterior_longitudinal_ligament'" in capsys.readouterr().out
    assert export_joint(load_model(new))["calibration"]["fitted_on"] == [
        *built_with, f"mjjoint fit {data_csv.name} for posterior_longitudinal_ligament"]


def test_default_form_is_the_projects_and_equals_x_xdot_on_tests():
    assert DEFAULT_FIT_FORM == "dissipative"
    recs = [_record(175, 1.0, noise=0.01, xdot=False), _record(173, 0.5, noise=0.01)]
    default, paper = _quiet_fit(recs), _quiet_fit(recs, form="x_xdot")
    assert default.pooled.form == "dissipative"
    np.testing.assert_array_equal(default.pooled.constants, paper.pooled.constants)
    np.testing.assert_array_equal(default.pooled.stderr, paper.pooled.stderr)


def test_ligaments_of_the_tests():
    assert (ligament_of("184"), ligament_of("173"), ligament_of("999"), ligament_of("r0.5")) == ("ALL", "PLL",
                                                                                                None, None)
    one = _quiet_fit([_record(184, 1.0), _record(185, 0.5)])
    assert one.yield_ligaments() == ("ALL",) and one.yield_ligaments("185") == ("ALL",)
    r = _record(184, 1.0)
    unknown = _quiet_fit([Record("a", r.t, r.x, r.F, r.xdot)])
    assert unknown.yield_ligaments() == ("ALL", "PLL") == unknown.yield_ligaments("a")


def test_pooling_ligaments_warns_and_skips_the_pooled_yield_check():
    recs = [_record(184, 1.0), _record(173, 0.5)]
    with pytest.warns(MixedLigamentWarning, match=r"ALL tests 184; PLL tests 173") as caught:
        report = fit_records(recs)
    assert "pooled R²" in str(caught[0].message)
    assert report.yield_ligaments() == ()
    assert (report.yield_ligaments("184"), report.yield_ligaments("173")) == (("ALL",), ("PLL",))
    renamed = [Record(f"my{r.test}", r.t, r.x, r.F, r.xdot) for r in recs]  # ids of unknown ligament
    with warnings.catch_warnings():
        warnings.simplefilter("error", MixedLigamentWarning)
        report = fit_records(renamed)
    assert report.yield_ligaments() == ("ALL", "PLL") == report.yield_ligaments("my184")
    partly = fit_records([recs[0], renamed[1]])  # one ALL test pooled with one of unknown ligament
    assert partly.yield_ligaments() == ()


@pytest.mark.slow
def test_fit_command_mixed_ligaments(tmp_path, capsys):
    path = tmp_path / "mixed.csv"
    write_records([_record(n, appendix_c()[n].rate, noise=0.01) for n in (184, 185, 173, 175)], path, xdot=True,
                  units_stated="lb-in-s")
    assert run_command(["fit", str(path)]) == 0
    captured = capsys.readouterr()
    assert captured.err.startswith("mjjoint: warning: pooling tests of different ligaments (ALL tests 184, 185; "
                                   "PLL tests 173, 175")
    pooled, *tests = captured.out.split("\ntest ")
    assert "Table 3.3 yield loads: not checked (tests of ligaments ALL, PLL pooled)" in pooled
    assert "yield load 138" not in pooled and "yield load 94.6" not in pooled
    for block in tests:
        lig, load = ("ALL", 138) if block.startswith(("184", "185")) else ("PLL", 94.6)
        assert block.count("Table 3.3") == 1 and f"Table 3.3 {lig} yield load {load} lb" in block


def test_fit_command_scene_needs_all_three(data_csv, tmp_path):
    with pytest.raises(InputError, match="--out"):
        run_command(["fit", str(data_csv), "--scene", "x.xml", "--element", "6"])


# --------------------------------------------------------------------------- within a corridor

def _cubic_samples():
    """A noisy cubic: samples (x, F) on x in [0, 1] and their least-squares fit."""
    rng = np.random.default_rng(7)
    x = np.linspace(0.0, 1.0, 60)
    F = 2.0 + 30.0 * x + 40.0 * x**2 - 20.0 * x**3 + rng.normal(0.0, 1.0, x.size)
    return x, F


def _fit(x, F, within=None):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IdentifiabilityWarning)  # no velocity: A5 undetermined
        return fit_law(x, np.zeros_like(x), F, form="off", within=within)


def test_within_loose_bounds_is_the_least_squares_fit():
    x, F = _cubic_samples()
    plain = _fit(x, F)
    at = np.linspace(0.1, 0.9, 9)
    p = np.polyval(np.array(plain.constants[:4])[::-1], at)
    loose = _fit(x, F, ForceBounds(at, p - 50.0, p + 50.0))
    assert loose.active_bounds == 0 and plain.active_bounds == 0
    assert np.allclose(loose.constants[:4], plain.constants[:4], rtol=1e-7, atol=1e-7)


def test_within_an_active_bound_is_the_equality_constrained_least_squares():
    """Cross-check against the KKT system of least squares with that one bound as an equality."""
    x, F = _cubic_samples()
    plain = _fit(x, F)
    x_cap = 0.5
    cap = float(np.polyval(np.array(plain.constants[:4])[::-1], x_cap)) - 3.0  # LS lies 3 above: must come down
    bounds = ForceBounds(np.array([0.25, x_cap, 0.75]), np.array([-100.0, -100.0, -100.0]),
                         np.array([100.0, cap, 100.0]), margin=0.0)
    fit = _fit(x, F, bounds)
    assert fit.active_bounds == 1
    V = np.vander(x, 4, increasing=True)
    c = np.vander([x_cap], 4, increasing=True)[0]
    kkt = np.block([[2 * V.T @ V, c[:, None]], [c[None, :], np.zeros((1, 1))]])
    expected = np.linalg.solve(kkt, np.concatenate([2 * V.T @ F, [cap]]))[:4]
    assert np.allclose(fit.constants[:4], expected, rtol=1e-6, atol=1e-6)
    assert float(c @ np.array(fit.constants[:4])) == pytest.approx(cap, abs=1e-7)
    assert fit.rms > plain.rms  # a constraint that bites costs misfit


def test_within_keeps_the_margin_clear():
    x, F = _cubic_samples()
    at = np.linspace(0.05, 0.95, 19)
    truth = 2.0 + 30.0 * at + 40.0 * at**2 - 20.0 * at**3
    low, high = truth - 0.6, truth + 0.6  # narrower than the noise: least squares leaves it somewhere
    fit = _fit(x, F, ForceBounds(at, low, high, margin=0.1))
    p = np.polyval(np.array(fit.constants[:4])[::-1], at)
    assert np.all(p >= low + 0.12 - 1e-7) and np.all(p <= high - 0.12 + 1e-7)
    assert fit.active_bounds >= 1


def test_within_bounds_no_cubic_meets_is_an_input_error():
    x, F = _cubic_samples()
    at = np.array([0.1, 0.2, 0.3, 0.4, 0.5])
    zigzag = np.array([0.0, 10.0, 0.0, 10.0, 0.0])
    with pytest.raises(InputError, match="within"):
        _fit(x, F, ForceBounds(at, zigzag, zigzag + 0.1))


@pytest.mark.parametrize("bad", [dict(x=[0.1, 0.2], low=[0.0], high=[1.0, 1.0]),
                                 dict(x=[0.1], low=[2.0], high=[1.0]),
                                 dict(x=[np.nan], low=[0.0], high=[1.0]),
                                 dict(x=[0.1], low=[0.0], high=[1.0], margin=0.5)])
def test_force_bounds_bad_input_names_the_field(bad):
    with pytest.raises(InputError, match="within"):
        ForceBounds(**{k: np.asarray(v, dtype=float) if k != "margin" else v for k, v in bad.items()})


def test_fit_records_within_applies_to_the_pooled_fit_only():
    x, F = _cubic_samples()
    recs = [Record(str(k), np.arange(30.0), x[k::2], F[k::2], np.zeros(30)) for k in (0, 1)]
    at = np.array([0.5])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IdentifiabilityWarning)
        plain = fit_records(recs)
        cap = float(np.polyval(np.array(plain.pooled.constants[:4])[::-1], 0.5)) - 2.0
        bounded = fit_records(recs, within=ForceBounds(at, np.array([-1e3]), np.array([cap]), margin=0.0))
    assert bounded.pooled.active_bounds == 1
    assert [f.constants for f in bounded.per_test.values()] == [f.constants for f in plain.per_test.values()]


def test_the_fit_label_survives_the_scene_text(tmp_path):
    """XML's special characters reach the scene's text and come back unchanged (MuJoCo writes such a text as
    CDATA; the scene's writer must carry it); only the list separator is replaced."""
    from pathlib import Path

    from mjjoint.cli.fit import fit_label
    from mjjoint.scene.edit import write_element_constants

    label = fit_label(Path("a;b<c>&'d\".csv"))
    assert label == "mjjoint fit a_b<c>&'d\".csv"
    out = tmp_path / "x.xml"
    constants = export_joint(load_model(scene_path("c7t1.xml")))["elements"][3]["constants"]
    write_element_constants(scene_path("c7t1.xml"), out, "6", constants, units="N-m-s", form="dissipative",
                            fitted_on=label)
    assert export_joint(load_model(out))["calibration"]["fitted_on"][-1] == (
        f"{label} for posterior_longitudinal_ligament")
    with pytest.raises(InputError, match="fitted_on"):
        write_element_constants(scene_path("c7t1.xml"), tmp_path / "y.xml", "6", [1.0] * 5, units="N-m-s",
                                form="dissipative", fitted_on="a; b")


def test_a_rising_fit_holds_its_slope_and_is_the_least_squares_with_its_active_slope():
    """A curve that flattens: the plain cubic peaks inside the data; with ``rising`` the slope at the band's end is
    the least allowed (an equality there: the KKT system's solution) and the rising branch ends past the band."""
    from mjjoint.ligament.fit import RISING_SLOPE

    x = np.linspace(0.0, 1.0, 60)
    F = 100.0 * np.minimum(x / 0.6, 1.0)  # a linear rise to a plateau
    plain = _fit(x, F)
    assert plain.branch.hi < 1.0  # the plain least squares leaves its rising branch inside the data
    at = np.linspace(0.1, 1.0, 10)
    band = ForceBounds(at, np.full(at.size, -500.0), np.full(at.size, 500.0), margin=0.0, rising=True)
    fit = _fit(x, F, band)
    a = np.array(fit.constants[:4])
    slope = np.polyval(np.polyder(a[::-1]), np.concatenate([[0.0], at]))
    least = RISING_SLOPE * 500.0 / 1.0  # of the band's largest force over its span (0 to 1)
    assert np.all(slope >= least - 1e-6) and fit.branch.hi > 1.0
    d = np.array([0.0, 1.0, 2.0, 3.0])  # d/dx of [1, x, x^2, x^3] at x = 1
    V = np.vander(x, 4, increasing=True)
    kkt = np.block([[2 * V.T @ V, d[:, None]], [d[None, :], np.zeros((1, 1))]])
    expected = np.linalg.solve(kkt, np.concatenate([2 * V.T @ F, [least]]))[:4]
    assert np.allclose(a, expected, rtol=1e-5, atol=1e-5)
    assert fit.active_bounds == 1 and fit.rms > plain.rms
    assert _fit(x, F, ForceBounds(at, band.low, band.high, margin=0.0)).branch.hi < 1.0  # default: force bounds only
