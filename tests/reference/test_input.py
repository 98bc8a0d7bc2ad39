"""Bad input (MODEL.md §11): an InputError naming the field, what is allowed and the file."""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import pytest

from mjjoint_reference import InputError, Loads, ReferenceError_, load_joint, load_loads
from tests.helpers import DATA

JOINT = DATA / "c7t1_paper.json"
RAMP = DATA / "loads_ramp.csv"


def _raw() -> dict:
    return json.loads(JOINT.read_text(encoding="utf-8"))


def _delete(path):
    def edit(d):
        *head, last = path
        for key in head:
            d = d[key]
        del d[last]
    return edit


def _set(path, value):
    def edit(d):
        *head, last = path
        for key in head:
            d = d[key]
        d[last] = value
    return edit


def _three_static(d):
    d["elements"][2]["initial_force"] = "static"


def _one_static(d):
    d["elements"][1]["initial_force"] = 5.0


def _circle_negative_radius(d):
    d["facets"]["c7"] = {"type": "circle", "center": [0.0, -2.0], "radius": -1.0, "branch": "upper"}


# (case id, edit of the joint dict, the field the error must name)
JOINT_CASES = [
    ("missing_top_level", _delete(["t1_facet_origin"]), "t1_facet_origin"),
    ("missing_initial_x32", _delete(["initial", "x32"]), "initial.x32"),
    ("missing_element_point", _delete(["elements", 1, "c7_point"]), "elements[1].c7_point"),
    ("missing_constants", _delete(["elements", 0, "constants"]), "elements[0].constants"),
    ("mistyped_alpha", _set(["alpha_deg"], "-22"), "alpha_deg"),
    ("mistyped_slack", _set(["slack"], "yes"), "slack"),
    ("mistyped_point", _set(["elements", 2, "t1_point"], "(0, 1)"), "elements[2].t1_point"),
    ("mistyped_constant", _set(["elements", 4, "constants", 2], "51818"), "elements[4].constants[2]"),
    ("mistyped_bool_number", _set(["initial", "x23"], True), "initial.x23"),
    ("mistyped_model", _set(["element_model"], "components"), "element_model"),
    ("nan_constant", _set(["elements", 2, "constants", 1], math.nan), "elements[2].constants[1]"),
    ("inf_point", _set(["elements", 3, "t1_point", 0], math.inf), "elements[3].t1_point[0]"),
    ("neg_inf_alpha", _set(["alpha_deg"], -math.inf), "alpha_deg"),
    ("nan_facet", _set(["facets", "t1", "coeffs", 2], math.nan), "facets.t1.coeffs[2]"),
    ("unknown_kind", _set(["elements", 0, "kind"], "spring"), "elements[0].kind"),
    ("empty_polynomial", _set(["facets", "t1", "coeffs"], []), "facets.t1.coeffs"),
    ("negative_radius", _circle_negative_radius, "facets.c7.radius"),
    ("tangency", _set(["initial", "x32"], -0.15), "initial"),
    ("three_static", _three_static, "elements[].initial_force"),
    ("one_static", _one_static, "elements[].initial_force"),
    ("constants_short", _set(["elements", 3, "constants"], [7.57, 1181.0, 25909.0, -209831.0]),
     "elements[3].constants"),
    ("constants_long", _set(["elements", 0, "constants"], [1, 2, 3, 4, 5, 6]), "elements[0].constants"),
]


def _check(exc: InputError, field: str, source=None):
    assert isinstance(exc, ReferenceError_)
    assert exc.field == field
    text = str(exc)
    assert f"'{field}'" in text, text
    assert exc.allowed and exc.allowed in text  # what is allowed
    if source is not None:
        assert exc.source == str(source)
        assert str(source) in text


@pytest.mark.parametrize(("edit", "field"), [c[1:] for c in JOINT_CASES], ids=[c[0] for c in JOINT_CASES])
def test_bad_joint_dict(edit, field):
    raw = _raw()
    edit(raw)
    with pytest.raises(InputError) as info:
        load_joint(raw)
    _check(info.value, field)


@pytest.mark.parametrize(("edit", "field"), [c[1:] for c in JOINT_CASES], ids=[c[0] for c in JOINT_CASES])
def test_bad_joint_file_names_the_file_and_field(tmp_path, edit, field):
    """Written as JSON, as a user's file would be: ``json.dumps`` writes NaN/Infinity literally."""
    raw = _raw()
    edit(raw)
    path = tmp_path / "joint.json"
    path.write_text(json.dumps(raw, indent=1), encoding="utf-8")
    with pytest.raises(InputError) as info:
        load_joint(path)
    _check(info.value, field, path)


@pytest.mark.parametrize("literal", ["NaN", "Infinity", "-Infinity"])
def test_json_non_finite_literal_names_the_field(tmp_path, literal):
    text = JOINT.read_text(encoding="utf-8").replace('"alpha_deg": -22.0', f'"alpha_deg": {literal}')
    assert literal in text
    path = tmp_path / "joint.json"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(InputError) as info:
        load_joint(path)
    _check(info.value, "alpha_deg", path)


def test_unreadable_and_invalid_joint_files(tmp_path):
    with pytest.raises(InputError) as info:
        load_joint(tmp_path / "absent.json")
    assert str(tmp_path / "absent.json") in str(info.value)
    path = tmp_path / "broken.json"
    path.write_text('{"schema": ', encoding="utf-8")
    with pytest.raises(InputError) as info:
        load_joint(path)
    assert str(path) in str(info.value)


def test_bad_option_override():
    joint = load_joint(JOINT)
    with pytest.raises(InputError) as info:
        joint.with_options(trig="small")
    _check(info.value, "trig")
    with pytest.raises(InputError) as info:
        joint.with_options(damping=1.0)
    _check(info.value, "damping")


# -- loads CSV --------------------------------------------------------------------------------

GOOD_ROWS = "0,0,-12,8\n0.002,-0.15,-12.28,8.42\n0.004,-0.3,-12.56,8.84\n"


def _loads_file(tmp_path, body: str, comment: str = "") -> Path:
    path = tmp_path / "loads.csv"
    path.write_text(f"# a test load history\n{comment}t,F13,F23,M3\n{body}", encoding="utf-8")
    return path


def test_good_loads_file_reads(tmp_path):
    lo = load_loads(_loads_file(tmp_path, GOOD_ROWS, "# units: lb-in-s\n"), "lb-in-s")
    assert len(lo) == 3 and lo.units == "lb-in-s"
    assert lo.row(2) == (-0.3, -12.56, 8.84)


@pytest.mark.parametrize(("body", "field"), [
    ("0,0,-12,8\n0.002,-0.15,-12.28,8.42\n0.002,-0.3,-12.56,8.84\n", "t (line 5)"),
    ("0,0,-12,8\n0.004,-0.15,-12.28,8.42\n0.002,-0.3,-12.56,8.84\n", "t (line 5)"),
    ("0,0,-12,8\n0.002,nan,-12.28,8.42\n", "F13 (line 4)"),
    ("0,0,-12,8\n0.002,-0.15,inf,8.42\n", "F23 (line 4)"),
    ("0,0,-12,-inf\n", "M3 (line 3)"),
])
def test_bad_loads_rows(tmp_path, body, field):
    path = _loads_file(tmp_path, body)
    with pytest.raises(InputError) as info:
        load_loads(path, "lb-in-s")
    _check(info.value, field, path)


def test_loads_units_must_match_the_joint(tmp_path):
    path = _loads_file(tmp_path, GOOD_ROWS, "# units: N-m-s\n")
    with pytest.raises(InputError) as info:
        load_loads(path, load_joint(JOINT).units)
    _check(info.value, "# units", path)
    assert "lb-in-s" in str(info.value) and "N-m-s" in str(info.value)


def test_loads_header_and_malformed_lines(tmp_path):
    path = tmp_path / "loads.csv"
    path.write_text("t,Fx,Fy,M\n0,0,0,0\n", encoding="utf-8")
    with pytest.raises(InputError) as info:
        load_loads(path)
    _check(info.value, "(header)", path)
    path.write_text("t,F13,F23,M3\n0,0,-12\n", encoding="utf-8")
    with pytest.raises(InputError) as info:
        load_loads(path)
    assert str(path) in str(info.value) and "line 2" in str(info.value)


def test_loads_from_arrays_validates():
    with pytest.raises(InputError) as info:
        Loads.from_arrays([0.0, 0.0], [0, 0], [0, 0], [0, 0])
    _check(info.value, "t (data row 2)")
    with pytest.raises(InputError) as info:
        Loads.from_arrays([0.0, 1.0], [0, math.nan], [0, 0], [0, 0])
    _check(info.value, "F13 (data row 2)")


def test_edits_leave_the_default_joint_valid():
    """The cases above fail because of their edit only: the unedited file is accepted."""
    raw = copy.deepcopy(_raw())
    assert load_joint(raw).units == "lb-in-s"
    assert len(load_loads(RAMP, "lb-in-s")) == 101
