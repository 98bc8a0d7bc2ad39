"""An element whose law is the ligament law through failure (MODEL.md §11, §18): the joint schema's ``law`` object on
both parsers, in the file's units, and every refusal naming its field (exit 2 on the command line)."""

from __future__ import annotations

import copy
import json

import pytest

from mjjoint import units
from mjjoint.errors import InputError
from mjjoint.model.joint import parse_joint
from mjjoint_reference import InputError as ReferenceInputError
from mjjoint_reference import parse_joint as reference_parse_joint
from mjjoint_reference.law.ligament_law import JOINT_KEYS
from tests.helpers import DATA, run_cli

LAWS = json.loads((DATA / "validation" / "mattucci_ligaments" / "failure_laws.json").read_text(encoding="utf-8"))
PLL = LAWS["laws"]["posterior_longitudinal"]["C7-T1"]
"""The fitted C7–T1 posterior longitudinal ligament (SI)."""
BASE = json.loads((DATA / "c7t1_paper.json").read_text(encoding="utf-8"))  # lb-in-s


def law_in(unit_system: str, fields: dict = PLL) -> dict:
    """The fitted law (or ``fields``, SI) as a joint file's ``law`` object in ``unit_system``."""
    si = {"kind": "ligament_failure", **{key: fields[field] for field, key in JOINT_KEYS.items()}}
    if unit_system == units.SI:
        return si
    out = dict(si)
    for key in ("toe_end", "yield", "failure", "decay"):
        out[key] = units.length(si[key], units.SI, unit_system)
    for key in ("yield_force", "failure_force"):
        out[key] = units.force(si[key], units.SI, unit_system)
    for key in ("stiffness", "toe_stiffness"):
        out[key] = units.stiffness(si[key], units.SI, unit_system)
    return out


def joint_with_law(law: dict | None = None, element: int = 4) -> dict:
    """The paper's joint, axial, with element ``element`` (default the posterior arch) on the law through failure."""
    joint = copy.deepcopy(BASE)
    joint["element_model"] = "axial"
    e = joint["elements"][element]
    del e["constants"]
    e.pop("tested_range", None)
    e["law"] = law_in(joint["units"]) if law is None else law
    return joint


def test_both_parsers_read_the_law_in_the_files_units():
    joint = joint_with_law()
    ref = reference_parse_joint(joint).elements[4].law
    eng = parse_joint(joint).elements[4].law
    assert ref.failure_deflection == pytest.approx(units.length(PLL["failure_m"], units.SI, units.US), rel=1e-15)
    # the engine side holds it in SI, converted back exactly
    assert eng.failure_deflection == pytest.approx(PLL["failure_m"], rel=1e-14)
    assert eng.stiffness == pytest.approx(PLL["stiffness_N_per_m"], rel=1e-14)
    assert eng.failure_force == pytest.approx(PLL["failure_force_N"], rel=1e-14)
    assert parse_joint(joint).elements[3].law is None  # the other elements stay Eq 2.1


def test_both_parsers_read_a_toe_slope_in_the_files_units():
    k0 = 0.25 * PLL["stiffness_N_per_m"]
    lift = 0.5 * k0 * PLL["toe_end_m"]  # the toe's slope lifts the linear region (and the peak with it) by k0 x_t/2
    sloped = dict(PLL, toe_stiffness_N_per_m=k0, yield_force_N=PLL["yield_force_N"] + lift,
                  failure_force_N=PLL["failure_force_N"] + lift)
    joint = joint_with_law(law_in(units.US, sloped))
    ref = reference_parse_joint(joint).elements[4].law
    eng = parse_joint(joint).elements[4].law
    assert ref.toe_stiffness == pytest.approx(units.stiffness(k0, units.SI, units.US), rel=1e-15)
    assert eng.toe_stiffness == pytest.approx(k0, rel=1e-14)


def _bad(change) -> tuple[dict, str]:
    law = law_in(units.US)
    field = change(law)
    return joint_with_law(law), field


@pytest.mark.parametrize("change, words", [
    (lambda law: (law.update(yield_force=law["yield_force"] * 1.01), "yield_force")[1], "regions must join"),
    (lambda law: (law.update(failure=law["yield"] * 0.9), "failure")[1], "failure before yield"),
    (lambda law: (law.update(stiffness=-law["stiffness"]), "stiffness")[1], "stiffness > 0 lb/in"),
    (lambda law: (law.update(decay=0.0), "decay")[1], "decay length > 0 in"),
    (lambda law: (law.update(failure_force=law["yield_force"]), "failure_force")[1], "without overshoot"),
    (lambda law: (law.pop("toe_end"), "toe_end")[1], "a finite number"),
    (lambda law: (law.update(kind="eq21"), "kind")[1], "ligament_failure"),
    (lambda law: (law.update(rate_sensitivity=-0.1), "rate_sensitivity")[1], "rate sensitivity >= 0"),
    (lambda law: (law.update(toe_stiffness=-1.0), "toe_stiffness")[1], "toe slope in [0, k"),
    (lambda law: (law.update(toe_stiffness=2 * law["stiffness"]), "toe_stiffness")[1], "toe slope in [0, k"),
])
def test_both_parsers_refuse_a_bad_law_naming_its_field(change, words):
    joint, field = _bad(change)
    expected = f"elements[4].law.{field}"
    with pytest.raises(ReferenceInputError) as ref:
        reference_parse_joint(joint)
    with pytest.raises(InputError) as eng:
        parse_joint(joint)
    for exc in (ref.value, eng.value):
        assert exc.field == expected and words in str(exc)


@pytest.mark.parametrize("edit, field", [
    (lambda j: j["elements"][4].__setitem__("constants", BASE["elements"][4]["constants"]), "elements[4].constants"),
    (lambda j: j["elements"][0].update(law=j["elements"][0].pop("constants") and law_in(units.US)),
     "elements[0].law"),  # the disc: a compression element
    (lambda j: j.__setitem__("element_model", "component"), "element_model"),
    (lambda j: j["elements"][4].__setitem__("initial_force", "static"), "elements[4].initial_force"),
    (lambda j: j["elements"][4].__setitem__("initial_force", 60.0), "elements[4].initial_force"),  # > F_f 54.6 lb
])
def test_both_parsers_refuse_a_law_where_it_cannot_be(edit, field):
    joint = joint_with_law()
    edit(joint)
    with pytest.raises(ReferenceInputError) as ref:
        reference_parse_joint(joint)
    with pytest.raises(InputError) as eng:
        parse_joint(joint)
    assert ref.value.field == eng.value.field == field


def test_the_command_line_exits_2_naming_the_file_and_field(tmp_path, capsys):
    law = law_in(units.US)
    law["failure"] = law["yield"] * 0.5
    path = tmp_path / "joint.json"
    path.write_text(json.dumps(joint_with_law(law)), encoding="utf-8")
    assert run_cli(["reference", path, DATA / "loads_ramp.csv", "--out", tmp_path / "out"]) == 2
    err = capsys.readouterr().err
    assert "joint.json" in err and "elements[4].law.failure" in err and "failure before yield" in err
