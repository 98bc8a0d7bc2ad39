"""The engine's and the reference's joint parsers hold one schema (docs/DESIGN.md §2a): the same keys are
known, the same ranges refused. The law and the initial state stay written twice; the schema does not."""

from __future__ import annotations

import copy
import json
import re
import warnings

import pytest

from mjjoint.errors import InputError
from mjjoint.model.geometry import parse_curve
from mjjoint.model.joint import parse_joint
from mjjoint_reference import InputError as ReferenceInputError
from mjjoint_reference import parse_joint as reference_parse_joint
from mjjoint_reference.joint.curves import parse_curve as reference_parse_curve
from tests.helpers import DATA

BASE = json.loads((DATA / "c7t1_paper.json").read_text(encoding="utf-8"))


def _with(path: tuple, value):
    joint = copy.deepcopy(BASE)
    obj = joint
    for key in path[:-1]:
        obj = obj[key]
    obj[path[-1]] = value
    return joint


@pytest.mark.parametrize("alpha", [90.0, -90.0, 120.0])
def test_both_parsers_refuse_a_facet_angle_outside_plus_minus_90_degrees(alpha):
    joint = _with(("alpha_deg",), alpha)
    with pytest.raises(ReferenceInputError, match="between -90 and 90"):
        reference_parse_joint(joint)
    with pytest.raises(InputError, match="between -90 and 90"):
        parse_joint(joint)


@pytest.mark.parametrize("path, typo, nearest", [
    ((), "slak", "slack"),
    (("velocity",), "fomr", "form"),
    (("initial",), "x_23", "x23"),
    (("elements", 0), "tested_rnage", "tested_range"),
    (("facets", "t1"), "coefs", "coeffs"),
])
def test_both_parsers_warn_about_the_same_unknown_key_with_its_nearest(path, typo, nearest):
    joint = copy.deepcopy(BASE)
    obj = joint
    for key in path:
        obj = obj[key]
    obj[typo] = 1
    messages = []
    for parse in (reference_parse_joint, parse_joint):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            parse(joint)
        found = [str(w.message) for w in caught if typo in str(w.message)]
        assert len(found) == 1 and nearest in found[0]
        messages.append(found[0])
    assert messages[0] == messages[1]


def test_the_shipped_joint_parses_silently_on_both_sides():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        reference_parse_joint(copy.deepcopy(BASE))
        parse_joint(copy.deepcopy(BASE))


@pytest.mark.parametrize("curve", [
    {"type": "polynomial", "coeffs": ["0.1", 0.2]},
    {"type": "polynomial", "coeffs": [True, 0.2]},
    {"type": "polynomial", "coeffs": []},
    {"type": "circle", "center": [0.0, 0.01], "radius": 0.01},
    {"type": "circle", "center": [0.0, 0.01], "radius": -0.01, "branch": "upper"},
    {"type": "circle", "center": [0.0], "radius": 0.01, "branch": "upper"},
    {"type": "spline", "coeffs": [0.1]},
])
def test_both_curve_parsers_refuse_the_same_curves(curve):
    with pytest.raises(ReferenceInputError) as ref:
        reference_parse_curve(curve, "facets.t1")
    with pytest.raises(InputError) as eng:
        parse_curve(curve, "facets.t1")
    assert ref.value.field == eng.value.field


@pytest.mark.parametrize("contact, velocity, refused", [("one-sided", False, "one of"),
                                                        ("unilateral", True, "quasi-static"),
                                                        ("unilateral", False, None)])
def test_both_parsers_hold_the_same_facet_contact_values(contact, velocity, refused):
    joint = _with(("facet_contact",), contact)
    joint["velocity"]["enabled"] = velocity
    if refused is None:
        assert reference_parse_joint(joint).facet_contact == contact
        parse_joint(joint)
        return
    with pytest.raises(ReferenceInputError, match=refused):
        reference_parse_joint(joint)
    with pytest.raises(InputError, match=refused):
        parse_joint(joint)


def _element_with(name: str, **changes) -> dict:
    joint = copy.deepcopy(BASE)
    element = next(e for e in joint["elements"] if e["name"] == name)
    element.update(changes)
    return joint


PLL = next(e for e in BASE["elements"] if e["name"] == "posterior_longitudinal_ligament")


@pytest.mark.parametrize("joint, words", [
    (_element_with("posterior_longitudinal_ligament", constants=[-c for c in PLL["constants"]]),
     ["posterior_longitudinal_ligament", "pulls", "0 ... 0.05 in", "-7.57"]),
    # rises only from 0.2 in on, beyond its tested 0 ... 0.05 in: no rising branch where it was tested
    (_element_with("posterior_longitudinal_ligament", constants=[10.0, -1200.0, 3000.0, 0.0, 262.0]),
     ["posterior_longitudinal_ligament", "rises", "0.2 in", "0 ... 0.05 in"]),
    (_element_with("anterior_longitudinal_ligament", constants=[5.0, 100.0, 0.0, 0.0, 0.0],
                   tested_range=[0.1, 0.2]),
     None),
], ids=["sign-flipped", "rises-too-late", "stated-range-ok"])
def test_both_parsers_refuse_a_tension_law_that_does_not_pull_where_it_was_tested(joint, words):
    if words is None:
        reference_parse_joint(joint)
        parse_joint(joint)
        return
    for parse, error in ((reference_parse_joint, ReferenceInputError), (parse_joint, InputError)):
        with pytest.raises(error) as info:
            parse(joint)
        text = str(info.value)
        assert "elements[3].constants" in text
        for word in words:
            assert word in text, (parse.__module__, text)


def test_a_stated_tested_range_is_the_one_checked():
    joint = _element_with("posterior_longitudinal_ligament", tested_range=[0.2, 0.3])  # beyond its rising branch
    for parse, error in ((reference_parse_joint, ReferenceInputError), (parse_joint, InputError)):
        with pytest.raises(error, match=re.escape("0.2 ... 0.3 in")):
            parse(joint)


@pytest.mark.parametrize("name", ["c7t1_paper.json", "c7t1_paper_m35.json", "c7t1_physiological.json"])
def test_every_shipped_joint_passes_the_tension_rule_on_both_sides(name):
    joint = json.loads((DATA / name).read_text(encoding="utf-8"))
    reference_parse_joint(joint)
    parse_joint(joint)
