"""The physiological joint: reproducible from its data, its law option cross-checked in both copies."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest

from mjjoint.errors import InputError
from mjjoint.law.tissue import TissueLaw
from mjjoint.ligament.fit import IdentifiabilityWarning, fit_records
from mjjoint.resources import data_path
from mjjoint.tools.physiological import build, ligament_fit, ligament_records, write_scene_asset
from mjjoint.validation.segment import run_reference
from mjjoint_reference import load_joint
from mjjoint_reference.law.law import LawSet, rising_branch, slack_zone
from tests.helpers import ASSETS
from tests.same_meaning import assert_same_file, assert_same_json


@pytest.fixture(scope="module")
def shipped():
    return json.loads(data_path("c7t1_physiological.json").read_text())


@pytest.mark.versions
@pytest.mark.slow
def test_shipped_joint_is_what_the_builder_gives(shipped):
    assert_same_json(build(), shipped, "c7t1_physiological.json")


@pytest.mark.versions
def test_shipped_scene_is_what_the_joint_gives(shipped, tmp_path):
    out = tmp_path / "s.xml"
    write_scene_asset(shipped, out)
    assert_same_file(out, ASSETS / "c7t1_physio.xml")


def test_calibration_says_what_was_fitted_on_what(shipped):
    cal = shipped["calibration"]
    assert "nightingale_c7t1_flexion" in cal["fitted_on"] and "nightingale_c7t1_extension" not in cal["fitted_on"]
    assert 0.001 < cal["disc_scale"] < 0.2
    lig = {e["name"]: e for e in shipped["elements"] if e["kind"] == "tension"}
    fit, tested = ligament_fit("anterior_longitudinal_ligament")
    assert lig["anterior_longitudinal_ligament"]["constants"][:4] == pytest.approx(fit.constants[:4], rel=1e-6)
    assert lig["anterior_longitudinal_ligament"]["tested_range"] == list(tested)
    assert all(e["constants"][4] == 0.0 for e in shipped["elements"])  # A5 not identifiable: 0


@pytest.mark.parametrize("name", ["anterior_longitudinal_ligament", "posterior_longitudinal_ligament",
                                  "posterior_arch_ligaments"])
@pytest.mark.slow
def test_law_copies_agree_on_the_physiological_laws_with_slack(shipped, name):
    c = np.array(next(e["constants"] for e in shipped["elements"] if e["name"] == name))
    law = TissueLaw(tuple(c), slack=True, units="N-m-s", form="off")
    zone = slack_zone(c, rising_branch(c))
    assert zone.kind == law.slack_rule.mode
    assert zone.x_s == pytest.approx(law.slack_rule.x_off, rel=1e-12, abs=1e-18)
    x = np.linspace(-2e-3, 6e-3, 4001)
    ref = LawSet(np.repeat(c[None, :], x.size, axis=0), "off", True)
    p_ref = ref.evaluate(x, np.zeros_like(x))[0]
    p_eng = np.asarray(law.force(x))
    scale = np.abs(c[0]) + np.abs(c[1] * x) + np.abs(c[2] * x**2) + np.abs(c[3] * x**3)
    assert np.max(np.abs(p_ref - p_eng) / scale) < 1e-12
    assert np.all(p_ref >= 0.0) and np.any(p_ref == 0.0) and np.any(p_ref > 0.0)


def test_reference_slack_rule_for_a_law_rising_everywhere():
    """A4 > 0 with A3² < 3 A2 A4: the rising branch is unbounded below; slack starts at the one real root."""
    c = np.array([-2.0, 100.0, 0.0, 50.0, 0.0])
    br = rising_branch(c)
    assert br.lo == -np.inf and br.hi == np.inf
    zone = slack_zone(c, br)
    assert zone.kind == "root"
    assert c[0] + c[1] * zone.x_s + c[3] * zone.x_s**3 == pytest.approx(0.0, abs=1e-12)
    assert zone.x_s == pytest.approx(TissueLaw(tuple(c), slack=True).slack_threshold, rel=1e-14)


def test_range_warnings_use_the_joints_own_tested_ranges():
    joint = load_joint(data_path("c7t1_physiological.json"))
    run = run_reference(joint, "flexion")
    assert any("tested range [0, 0.00475] m" in w for w in run.warnings)


def test_arch_fit_rests_on_its_corridor_where_least_squares_overshoots(shipped):
    """Plain least squares on the same samples leaves the arch corridor; the shipped ``within`` fit does not."""
    records, bounds, _ = ligament_records("posterior_arch_ligaments")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IdentifiabilityWarning)
        plain = fit_records(records, units="N-m-s").pooled
    fit, _ = ligament_fit("posterior_arch_ligaments")
    p_plain = np.polyval(np.array(plain.constants[:4])[::-1], bounds.x)
    p_fit = np.polyval(np.array(fit.constants[:4])[::-1], bounds.x)
    over = bounds.x[p_plain > bounds.high] * 1e3
    assert over.tolist() == pytest.approx([2.5, 2.75])  # measured: 50.75 N > 48.76 N, 62.05 N > 60.41 N
    assert fit.active_bounds >= 1
    assert np.all(p_fit >= bounds.low) and np.all(p_fit <= bounds.high)
    assert plain.rms < fit.rms < 1.01 * plain.rms  # the constraint costs < 1 % of the misfit
    arch = next(e for e in shipped["elements"] if e["name"] == "posterior_arch_ligaments")
    assert arch["constants"][:4] == pytest.approx(fit.constants[:4], rel=1e-6)
    assert shipped["calibration"]["ligaments"]["posterior_arch_ligaments"]["active_bounds"] == fit.active_bounds


@pytest.mark.slow
def test_fit_command_within_reproduces_the_shipped_arch_constants(shipped, tmp_path, capsys):
    """`mjjoint fit DATA.csv --within CORRIDOR.csv`: the command gives the shipped posterior-arch law."""
    from mjjoint.ligament.records import write_records
    from tests.helpers import run_command

    records, bounds, _ = ligament_records("posterior_arch_ligaments")
    write_records(records, tmp_path / "arch.csv", xdot=True)
    rows = ["# units: N-m-s", "x,low,high", *(f"{float(x)!r},{float(lo)!r},{float(hi)!r}" for x, lo, hi in
                                              zip(bounds.x, bounds.low, bounds.high, strict=True))]
    (tmp_path / "corridor.csv").write_text("\n".join(rows) + "\n")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IdentifiabilityWarning)
        rc = run_command(["fit", str(tmp_path / "arch.csv"), "--units", "SI", "--within",
                          str(tmp_path / "corridor.csv"), "--json"])
    out = json.loads(capsys.readouterr().out)
    arch = next(e for e in shipped["elements"] if e["name"] == "posterior_arch_ligaments")
    assert rc == 0 and out["active_bounds"] == 1
    assert out["A"][:4] == pytest.approx(arch["constants"][:4], rel=1e-6)
    (tmp_path / "bad.csv").write_text("x,low,high\n0.001,5,4\n")
    with pytest.raises(InputError, match=r"bad\.csv"):
        run_command(["fit", str(tmp_path / "arch.csv"), "--units", "SI", "--within", str(tmp_path / "bad.csv")])
