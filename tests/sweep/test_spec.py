"""Sweep descriptions: the operations on the joint, the designs, and the errors before any case runs."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mjjoint.errors import InputError
from mjjoint.resources import data_path
from mjjoint.sweep.ops import facet_angle, load_scale, resolve_path, set_path, table_4_1_constants
from mjjoint.sweep.spec import load_spec, parse_spec

BASE = json.loads(data_path("c7t1_paper.json").read_text(encoding="utf-8"))
M35 = json.loads(data_path("c7t1_paper_m35.json").read_text(encoding="utf-8"))


def _leaves(a, b, path=""):
    """(path, |a − b|) of every numeric leaf; every other leaf must be equal."""
    if isinstance(a, dict):
        assert set(a) == set(b), path
        for key in a:
            yield from _leaves(a[key], b[key], f"{path}.{key}")
    elif isinstance(a, list):
        assert len(a) == len(b), path
        for i, (u, v) in enumerate(zip(a, b, strict=True)):
            yield from _leaves(u, v, f"{path}[{i}]")
    elif isinstance(a, (int, float)) and not isinstance(a, bool):
        yield path, abs(a - b)
    else:
        assert a == b, path


def test_facet_angle_reproduces_the_m35_file():
    made = facet_angle(BASE, -35.0)
    # the calibration block holds the fit's results for each file, not inputs
    made, target = ({k: v for k, v in d.items() if k != "calibration"} for d in (made, M35))
    worst = max(_leaves(made, target), key=lambda item: item[1])
    assert worst[1] <= 1e-12, worst
    assert BASE["alpha_deg"] == -22.0  # the input is not modified


def test_set_path_addresses_elements_by_name_and_keeps_the_input():
    changed = set_path(BASE, "elements.posterior_longitudinal_ligament.constants[4]", 100.0)
    assert changed["elements"][3]["constants"][4] == 100.0
    assert BASE["elements"][3]["constants"][4] == 262.0
    assert changed["elements"][0] is BASE["elements"][0]  # only the path is copied
    with pytest.raises(InputError, match="true or false"):
        set_path(BASE, "velocity.enabled", 1.0)


def test_load_scale_and_constant_sets():
    table = np.array([[0.0, 0.0, -12.0, 8.0], [0.1, -10.0, -30.0, 40.0]])
    np.testing.assert_allclose(load_scale(table, 0.5)[1], [0.1, -5.0, -21.0, 24.0])
    sets = table_4_1_constants(BASE, "184/175")
    assert sets["elements"][2]["constants"][1] == 541.91  # A.L.L. test 184
    assert sets["elements"][4]["constants"][0] == pytest.approx(2 * 7.20)  # arch = 2 x P.L.L. test 175


@pytest.mark.parametrize(("change", "field", "message"), [
    ({"path": "elements.no_such_ligament.constants[4]", "values": [1.0]}, "parameters[0].path", "one of"),
    ({"path": "elements.disc_anterior.constants[9]", "values": [1.0]}, "parameters[0].path", "length 5"),
    ({"path": "velocity.damping", "values": [1.0]}, "parameters[0].path", "a key that exists"),
    ({"op": "facet_angle", "values": [-22.0, 95.0]}, "parameters[0].values", "strictly between -90 and 90"),
    ({"path": "elements.disc_anterior.initial_force", "values": ["static", 3.0]}, "parameters[0].values",
     "the type of the value"),
    ({"path": "elements.anterior_longitudinal_ligament.initial_force", "values": [5.0, 4000.0]},
     "parameters[0].values", "initial force between"),
    ({"op": "load_scale", "values": [0.5, 2.0], "max": 1.5}, "parameters[0].values", "<= 1.5"),
    ({"op": "load_scale", "values": []}, "parameters[0].values", "non-empty"),
    ({"op": "load_scale", "range": {"start": 0.5, "stop": 1.5, "num": 0}}, "parameters[0].range.num", "empty grid"),
    ({"op": "load_scale", "range": {"start": 1.5, "stop": 0.5, "step": 0.1}}, "parameters[0].range", "empty"),
    ({"op": "load_scale", "distribution": {"kind": "uniform", "low": 0, "high": 1}},
     "parameters[0].distribution", "latin_hypercube"),
    ({"op": "twist", "values": [1.0]}, "parameters[0].op", "one of"),
])
def test_bad_descriptions_fail_before_any_case_runs(change, field, message):
    with pytest.raises(InputError, match=message) as info:
        parse_spec({"parameters": [change]})
    assert info.value.field == field


@pytest.mark.parametrize(("spec", "field"), [
    ({"parameters": []}, "parameters"),
    ({"parameters": [{"op": "load_scale", "values": [1.0]}], "outputs": {"summary": ["peak_gamma"]}},
     "outputs.summary"),
    ({"parameters": [{"op": "load_scale", "values": [1.0]}], "colour": "red"}, "colour"),
    ({"parameters": [{"op": "load_scale", "values": [1.0]}], "combine": {"rule": "latin_hypercube"}},
     "combine.samples"),
    ({"parameters": [{"op": "load_scale", "values": [1.0]}], "solver": {"kind": "opensim"}}, "solver.kind"),
    ({"parameters": [{"op": "load_scale", "values": [1.0]}], "joint": "nothing_here.json"}, "joint"),
])
def test_bad_sections(spec, field):
    with pytest.raises(InputError) as info:
        parse_spec(spec)
    assert info.value.field == field


def test_designs():
    alpha = {"name": "alpha", "op": "facet_angle", "values": [-15.0, -22.0, -35.0]}
    scale = {"name": "scale", "op": "load_scale", "range": {"start": 0.5, "stop": 1.5, "num": 3}}
    grid = parse_spec({"parameters": [alpha, scale]})
    assert len(grid.cases) == 9 and grid.cases[4].values == {"alpha": -22.0, "scale": 1.0}
    oat = parse_spec({"parameters": [alpha, scale], "combine": {"rule": "one_at_a_time"}})
    assert [c.role for c in oat.cases][:2] == ["base", "design"] and len(oat.cases) == 5
    lhs = {"parameters": [alpha | {"values": None, "distribution": {"kind": "uniform", "low": -40, "high": -15}},
                          scale], "combine": {"rule": "latin_hypercube", "samples": 16, "seed": 3},
           "sensitivity": {"step": 0.01}}
    lhs["parameters"][0] = {k: v for k, v in lhs["parameters"][0].items() if v is not None}
    a, b = parse_spec(lhs), parse_spec(lhs)
    assert [c.values for c in a.cases] == [c.values for c in b.cases]  # the seed fixes the design
    values = sorted(c.values["alpha"] for c in a.cases if c.role == "design")
    assert len(values) == 16 and -40 <= values[0] and values[-1] <= -15
    assert len({int((v + 40) / 25 * 16) for v in values}) == 16  # one sample per stratum
    assert [c.role for c in a.cases[16:]] == ["base", "fd-", "fd+", "fd-", "fd+"]
    assert a.fingerprint == b.fingerprint != grid.fingerprint


def test_shipped_study_and_toml(tmp_path):
    study = load_spec(data_path("study_chapter5.toml"))
    assert len(study.cases) == 7 * 2 * 5 + 3
    assert {c.values["alpha_deg"] for c in study.cases} >= {-15.0, -22.0, -35.0, -45.0}
    bad = tmp_path / "bad.toml"
    bad.write_text('[[parameters]]\npath = "elements.nothing.constants[0]"\nvalues = [1.0]\n', encoding="utf-8")
    with pytest.raises(InputError, match=r"bad\.toml"):
        load_spec(bad)
    assert resolve_path(BASE, "initial.x23") == (BASE["initial"], "x23")
