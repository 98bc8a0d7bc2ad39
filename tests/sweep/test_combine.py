"""The sweeps' shared parameters and combine rules (mjjoint/sweep/parameters.py, combine.py), on both kinds."""

from __future__ import annotations

import pytest

from mjjoint.errors import InputError
from mjjoint.sweep.combine import cases, design
from mjjoint.sweep.impact_spec import SCHEMA as IMPACT_SCHEMA
from mjjoint.sweep.impact_spec import parse_impact_sweep
from mjjoint.sweep.parameters import Parameter, parse_values
from mjjoint.sweep.spec import parse_spec
from tests.helpers import DATA

A = Parameter(name="a", values=(1.0, 2.0), base=1.0)
B = Parameter(name="b", values=("x", "y"), base="x")


def test_the_rules_give_the_cases_written_by_hand():
    assert design((A, B), "grid") == [{"a": 1.0, "b": "x"}, {"a": 1.0, "b": "y"}, {"a": 2.0, "b": "x"},
                                      {"a": 2.0, "b": "y"}]
    assert design((A, B), "zip") == [{"a": 1.0, "b": "x"}, {"a": 2.0, "b": "y"}]
    assert design((A, B), "one_at_a_time") == [{"a": 1.0, "b": "x"}, {"a": 2.0, "b": "x"}, {"a": 1.0, "b": "y"}]
    with_fd = cases((A, B), "zip", step=0.5)
    assert [(c.role, c.fd_parameter, c.values["a"]) for c in with_fd] == [
        ("design", "", 1.0), ("design", "", 2.0), ("base", "", 1.0), ("fd-", "a", 0.5), ("fd+", "a", 1.5)]


def test_zip_refuses_unequal_lengths_naming_the_field():
    with pytest.raises(InputError) as err:
        design((A, Parameter(name="c", values=(1.0,))), "zip", where="combine.rule")
    assert err.value.field == "combine.rule"


def test_values_ranges_and_steps():
    assert parse_values({"range": {"start": 0.5, "stop": 1.5, "num": 3}}, "p") == ((0.5, 1.0, 1.5), None)
    assert parse_values({"range": {"start": 0.0, "stop": 1.0, "step": 0.25}}, "p")[0] == (0.0, 0.25, 0.5, 0.75, 1.0)
    with pytest.raises(InputError) as err:
        parse_values({"distribution": {"kind": "uniform", "low": 0, "high": 1}}, "p", distributions=False)
    assert err.value.field == "p"


def test_a_joint_sweep_zips_and_an_impact_sweep_takes_a_range():
    spec = parse_spec({"name": "z", "combine": {"rule": "zip"}, "parameters": [
        {"name": "alpha", "op": "facet_angle", "values": [-20.0, -30.0]},
        {"name": "s", "op": "load_scale", "values": [0.5, 1.0]}]}, DATA)
    assert [c.values for c in spec.cases] == [{"alpha": -20.0, "s": 0.5}, {"alpha": -30.0, "s": 1.0}]
    impact = parse_impact_sweep({"schema": IMPACT_SCHEMA, "parameter": [
        {"name": "pulse.amplitude", "range": {"start": 0.5, "stop": 1.5, "num": 3}}]})
    assert [c.values["pulse.amplitude"] for c in impact.cases] == [0.5, 1.0, 1.5]
    with pytest.raises(InputError) as err:
        parse_impact_sweep({"schema": IMPACT_SCHEMA, "parameter": [
            {"name": "pulse.amplitude", "range": {"start": 0.0, "stop": 1.0, "num": 2}}]})
    assert err.value.field == "parameter[0].values"  # a scale factor 0
