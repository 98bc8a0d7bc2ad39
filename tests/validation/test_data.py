"""The validation data sets: loaders (bad files name the file), the corridor method, the shipped numbers."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mjjoint.cli.app import main
from mjjoint.errors import InputError
from mjjoint.resources import data_path
from mjjoint.validation.corridor import corridor, monotone_envelope, sample_curve
from mjjoint.validation.data import load_ligament_curves, load_segment_curves
from mjjoint.validation.elements import data_curves, grid_for
from mjjoint.validation.report import segment_corridor


def test_shipped_segment_corridors_are_the_published_c7t1_numbers():
    """Issue 15 quotes 6.1 ± 2.1° (3.9–10.0°) flexion and 4.4 ± 1.4° (2.6–6.2°) extension at 2 N·m, 9 specimens."""
    curves = load_segment_curves()
    flex = segment_corridor(curves, "flexion", at=(2.0,))
    ext = segment_corridor(curves, "extension", at=(2.0,))
    assert flex.n[0] == ext.n[0] == 9
    assert (round(flex.mean[0], 1), round(flex.sd[0], 1), round(flex.low[0], 1), round(flex.high[0], 1)) == \
        (6.1, 2.1, 3.9, 10.0)
    assert (round(ext.mean[0], 1), round(ext.sd[0], 1), round(ext.low[0], 1), round(ext.high[0], 1)) == \
        (4.4, 1.4, 2.6, 6.2)
    assert {c.level for c in curves} == {"C3C4", "C4C5", "C5C6", "C6C7", "C7T1"}


@pytest.mark.parametrize("level, direction, n, mean, sd, low, high", [
    ("C3C4", "flexion", 12, 9.92, 1.59, 7.43, 12.20), ("C3C4", "extension", 12, 6.63, 2.50, 2.69, 11.05),
    ("C4C5", "flexion", 7, 7.28, 2.38, 4.86, 11.43), ("C4C5", "extension", 12, 6.67, 2.36, 3.06, 10.42),
    ("C5C6", "flexion", 12, 11.33, 2.80, 6.36, 15.77), ("C5C6", "extension", 12, 6.91, 2.67, 4.35, 14.16),
])
def test_shipped_per_level_corridors_at_2_nm_are_the_readme_numbers(level, direction, n, mean, sd, low, high):
    c = segment_corridor(load_segment_curves(), direction, at=(2.0,), level=level)
    assert c.n[0] == n
    assert [round(float(v[0]), 2) for v in (c.mean, c.sd, c.low, c.high)] == [mean, sd, low, high]


@pytest.mark.slow
def test_full_ligament_curves_extend_the_no_failure_curves_to_their_peak():
    """README: 83 of the 84 'No Failure' curves are the first samples of their full curve; the peaks are
    ligament_failure.csv's."""
    full = {(c.ligament, c.specimen, c.side, c.level): c for c in load_ligament_curves(full=True)}
    short = load_ligament_curves()
    assert len(full) == len(short) == 84
    prefix = [k for k, c in ((( c.ligament, c.specimen, c.side, c.level), c) for c in short)
              if np.array_equal(full[k].force[:c.force.size], c.force)]
    assert len(prefix) == 83
    lower = [k for k, c in (((c.ligament, c.specimen, c.side, c.level), c) for c in short)
             if full[k].force.max() < c.force.max()]
    assert lower == [("capsular", "C090033", "A", "C3-C4")]  # its full curve starts at the peak (README)


def test_high_rate_full_curves_peak_at_their_sheets_failure_forces():
    """README: 100 curves of the five ligaments; 91 peak within 0.1 N of the Results sheet's failure force (the
    rate_failure_points.csv row of the same specimen, side and level), the seven others as listed there."""
    from mjjoint.validation.data import LIGAMENT_HIGH_RATE_FILE
    from mjjoint.validation.failure_rates import load_failure_points

    curves = load_ligament_curves(data_path(LIGAMENT_HIGH_RATE_FILE))
    count = {lig: sum(c.ligament == lig for c in curves) for lig in {c.ligament for c in curves}}
    assert count == {"anterior_longitudinal": 13, "capsular": 36, "interspinous": 17, "ligamentum_flavum": 15,
                     "posterior_longitudinal": 19}
    sheet = {(p.ligament, p.specimen, p.side, p.level): p.force for p in load_failure_points() if p.rate == "high"}
    gaps = {(c.ligament, c.specimen, c.side, c.level): abs(float(c.force.max()) - sheet[c.ligament, c.specimen,
                                                                                             c.side, c.level])
            for c in curves}
    assert sum(g <= 0.1 for g in gaps.values()) == 91 and sum(g <= 0.5 for g in gaps.values()) == 93
    assert {k for k, g in gaps.items() if g > 10.0} == {("interspinous", "S081076", "", "C7-T1"),
                                                         ("interspinous", "S090017", "", "C6-C7"),
                                                         ("anterior_longitudinal", "S090017", "", "C6-C7"),
                                                         ("capsular", "S090017", "A", "C6-C7")}


@pytest.mark.slow
def test_shipped_ligament_numbers_at_1_27_mm():
    """Issue 15: ALL 19–226 N, PLL 81–201 N... at 1.27 mm; flavum + interspinous 4–22 N (C7–T1)."""
    curves = load_ligament_curves()
    all_ = corridor(data_curves(curves, ("anterior_longitudinal",)), [1.27e-3], min_specimens=2)
    arch = corridor(data_curves(curves, ("ligamentum_flavum", "interspinous")), [1.27e-3], min_specimens=2)
    assert (round(all_.low[0]), round(all_.high[0])) == (19, 226)
    assert (round(arch.low[0]), round(arch.high[0])) == (4, 22) and arch.n[0] == 5
    assert all(c.deflection.max() < 0.02 for c in curves)  # read in mm, held in m


def test_corridor_range_mean_sd_and_no_extrapolation():
    a = ("a", np.array([0.0, 1.0, 2.0]), np.array([0.0, 10.0, 20.0]))
    b = ("b", np.array([0.0, 1.0, 3.0]), np.array([0.0, 30.0, 50.0]))
    c = ("c", np.array([0.0, 1.0]), np.array([0.0, 20.0]))
    cor = corridor([a, b, c], [0.5, 1.0, 2.0], min_specimens=2)
    assert list(cor.n) == [3, 3, 2]
    assert cor.low[1] == 10.0 and cor.high[1] == 30.0 and cor.mean[1] == 20.0 and cor.sd[1] == pytest.approx(10.0)
    assert cor.low[2] == 20.0 and cor.high[2] == 40.0  # c does not reach 2.0: left out, not extrapolated
    cor3 = corridor([a, b, c], [2.0], min_specimens=3)
    assert not cor3.defined()[0]
    with pytest.raises(ValueError):
        corridor([a], [1.0], min_specimens=1)


def test_monotone_envelope_drops_back_steps():
    x = np.array([0.0, 0.2, 0.1, 0.3, 0.3, 0.5])
    y = np.array([0.0, 2.0, 9.0, 3.0, 7.0, 5.0])
    xe, ye = monotone_envelope(x, y)
    assert list(xe) == [0.0, 0.2, 0.3, 0.5] and list(ye) == [0.0, 2.0, 3.0, 5.0]
    assert np.isnan(sample_curve(x, y, [0.6])[0]) and sample_curve(x, y, [0.4])[0] == pytest.approx(4.0)


def test_element_grid_stops_where_fewer_than_three_specimens_reach():
    curves = [(s, np.linspace(0, e, 5), np.linspace(0, 1, 5)) for s, e in
              (("a", 1.1e-3), ("b", 0.8e-3), ("c", 2e-3), ("d", 0.3e-3))]
    assert np.allclose(grid_for(curves) * 1e3, [0.25, 0.5, 0.75])


def _segment_file(tmp_path, body):
    p = tmp_path / "seg.csv"
    p.write_text("study,test_id,ref_id,specimen,sex,age_y,level,direction,0.0,0.1\n" + body)
    return p


@pytest.mark.parametrize("body, field", [
    ("S,1,R,B1,f,40,C7T1,flexion,0.0,abc\n", "0.1 (line 2)"),
    ("S,1,R,B1,f,40,C7T1,sideways,0.0,1.0\n", "direction (line 2)"),
    ("S,1,R,B1,f,40,C7T1,flexion,0.0\n", "(line 2)"),
    ("S,1,R,B1,f,40,C7T1,flexion,,1.0\n", "rotations (line 2)"),
])
def test_bad_segment_files_name_the_file_and_field(tmp_path, body, field):
    p = _segment_file(tmp_path, body)
    with pytest.raises(InputError) as info:
        load_segment_curves(p)
    assert str(p) in str(info.value) and field in str(info.value)


def test_bad_ligament_file_and_missing_file(tmp_path):
    p = tmp_path / "lig.csv"
    p.write_text("ligament,specimen,side,level,excluded_in_source_average,source_file,deflection_mm,force_N\n"
                 "interspinous,X1,,C7-T1,2,f.csv,0.1,1.0\n")
    with pytest.raises(InputError, match="excluded_in_source_average"):
        load_ligament_curves(p)
    p.write_text("ligament,specimen\nx,y\n")
    with pytest.raises(InputError, match="deflection_mm"):
        load_ligament_curves(p)
    with pytest.raises(InputError, match=r"nope\.csv"):
        load_ligament_curves(tmp_path / "nope.csv")


def test_validate_bad_input_exits_2_naming_the_file(tmp_path, capsys):
    bad = tmp_path / "joint.json"
    bad.write_text("{not json")
    assert main(["validate", str(bad)]) == 2
    assert str(bad) in capsys.readouterr().err
    wrong = tmp_path / "joint2.json"
    obj = json.loads(data_path("c7t1_paper.json").read_text())
    obj["elements"][0]["constants"] = [1.0, 2.0]
    wrong.write_text(json.dumps(obj))
    assert main(["validate", str(wrong)]) == 2
    err = capsys.readouterr().err
    assert str(wrong) in err and "constants" in err
    assert main(["validate", str(tmp_path / "missing.json")]) == 2


def test_the_full_o_c2_file_holds_both_series_and_agrees_with_the_hinge_data():
    """upper_neck/README.md: 25 female + 22 male rows; the 2002 rows agree with c0c2_moment_rotation.csv."""
    full = load_segment_curves(data_path("neck/upper_neck/c0c2_moment_rotation_full.csv"))
    assert len(full) == 47 and {c.level for c in full} == {"C0C2"}
    assert sum(c.sex == "m" for c in full) == 22 and sum(c.study == "Nightingale2002" for c in full) == 25
    lines = [ln for ln in data_path("neck/upper_neck/c0c2_moment_rotation.csv").read_text().splitlines()
             if ln and not ln.startswith("#")][1:]
    by_test = {(c.test_id, c.direction): c for c in full}
    for ln in lines:
        test_id, _, _, _, direction, *cells = ln.split(",")
        c = by_test[(test_id, direction)]
        for m, cell in zip((1.0, 2.0), cells[:2], strict=True):
            assert abs(sample_curve(c.moment, c.rotation, [m])[0] - float(cell)) <= 5.5e-4  # both files rounded
    males = [(c.specimen, c.moment, c.rotation) for c in full if c.sex == "m" and c.direction == "flexion"]
    at = corridor(males, [3.5])
    assert at.n[0] == 10 and round(float(at.mean[0]), 2) == 25.34
