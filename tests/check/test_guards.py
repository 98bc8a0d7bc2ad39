"""The comparison never judges a partial or approximate history as a pass."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mjjoint import units
from mjjoint.check.compare import BOUNDS, _check_engine_converged, compare, deviation, subdivide
from mjjoint.cli.app import main
from mjjoint.engine.scene import Scene
from mjjoint.errors import ConvergenceError
from mjjoint.scene.configure import Options
from mjjoint_reference import Loads, load_joint, load_loads, solve_history
from tests.helpers import DEFAULT, ROOT

_RAW = load_loads(ROOT / "mjjoint" / "data" / "loads_ramp.csv")
RAMP = units.loads(np.column_stack([_RAW.t, _RAW.F13, _RAW.F23, _RAW.M3]), "lb-in-s", "N-m-s")


def test_an_engine_step_that_did_not_converge_is_an_error():
    columns = {"t": np.array([0.0, 0.1, 0.2]), "converged": np.array([1.0, 0.0, 1.0]),
               "residual_inf": np.array([0.0, 3.0, 0.0]), "iterations": np.array([4.0, 60.0, 3.0])}
    with pytest.raises(ConvergenceError, match=r"engine: load step 1 .* after 60 Newton iterations") as info:
        _check_engine_converged(columns)
    assert info.value.step == 1


@pytest.mark.slow
def test_reference_converges_on_the_subdivided_axial_history():
    """In SI on 0.125 ms steps the residual's rounding floor is ≈ 2e-12 N; Newton must accept it
    (the dynamic comparison used to compare a reference that had stopped at 13 of 101 rows)."""
    joint = load_joint(Scene(DEFAULT, options=Options("axial", True, "dissipative", False),
                             loads0=tuple(RAMP[0, 1:])).exported())
    history = solve_history(joint, Loads.from_arrays(*subdivide(RAMP, 16).T))
    assert history.ok, history.failure
    assert len(history.steps) == 16 * (len(RAMP) - 1) + 1


@pytest.mark.slow
def test_dynamic_axial_deviation_is_inertia_not_integration_error():
    """The axial model's dynamic run departs from the quasi-static path by C7's inertia, not by numerics.

    With the literature mass properties (mjjoint.model.inertials) the posterior disc force f4 rings at
    ≈ 1.2 % of its range for a few ms after the ramp starts from rest (assets/README.md); the
    comparison must be of complete histories, its deviations must not move when the engine's time
    step is halved (so they are physics), and once the start-up has died out (t ≥ 20 ms) every
    quantity must be within DESIGN.md §5's 1 %.
    """
    axial = Options("axial", True, "dissipative", False)
    c = compare(DEFAULT, RAMP, mode="dynamic", options=axial, against="quasistatic", integrator="Euler", timestep=1e-5)
    half = compare(DEFAULT, RAMP, mode="dynamic", options=axial, timestep=5e-6, against="quasistatic",
                   integrator="Euler")
    assert len(c.reference["t"]) == len(c.engine["t"]) == len(RAMP)
    for name, q in c.quantities.items():
        assert q["max_rel"] == pytest.approx(half.quantities[name]["max_rel"], rel=0.02, abs=1e-4), name
    late = np.asarray(c.engine["t"]) >= 0.02
    for name, q in c.quantities.items():
        assert q["max_rel"] <= 2e-2, (name, q)  # the start-up: f4 ≈ 1.1 %, the rest ≤ 0.3 %
        assert deviation(np.asarray(c.engine[name])[late], np.asarray(c.reference[name])[late])[1] <= q["bound"], name


def test_contact_on_polynomial_facets_is_judged():
    """The one-sided facet acts on the parabolas (the follower's gap slide), not on their osculating circles (which
    were 8e-3 of range off): quasi-static contact mode holds the polynomial scenes' bound."""
    c = compare(DEFAULT, RAMP[::10], facet="contact")
    assert "bound_note" not in c.settings
    assert all(q["bound"] == BOUNDS["quasistatic_polynomial_contact"] and q["pass"] for q in c.quantities.values())
    assert max(q["max_rel"] for q in c.quantities.values()) < 1e-5


@pytest.mark.slow
def test_dynamic_runs_on_the_load_table_clock():
    """A history that starts at t = 1 s is the same physics as one that starts at 0."""
    shifted = RAMP[::4].copy()
    shifted[:, 0] += 1.0
    a = compare(DEFAULT, RAMP[::4], mode="dynamic", against="quasistatic", integrator="Euler", timestep=1e-5)
    b = compare(DEFAULT, shifted, mode="dynamic", against="quasistatic", integrator="Euler", timestep=1e-5)
    for name in ("gamma", "F8"):
        assert np.allclose(a.engine[name], b.engine[name], rtol=1e-6, atol=1e-12), name


@pytest.mark.slow
def test_an_unstable_dynamic_run_fails():
    from mjjoint.engine.quasistatic import HazardWarning

    with pytest.warns(HazardWarning, match="unstable by t = "):
        c = compare(DEFAULT, RAMP, mode="dynamic", options=Options("component", True, "x_xdot", False),
                    against="quasistatic", integrator="Euler", timestep=1e-5)
    assert c.settings["unstable"] and not c.passed


def test_engine_parser_defaults_match_the_reference():
    import json

    from mjjoint.model.joint import parse_joint as engine_parse

    joint = json.loads((ROOT / "mjjoint" / "data" / "c7t1_paper.json").read_text())
    del joint["velocity"]["form"]
    assert engine_parse(joint).velocity_form == load_joint(joint).velocity_form == "dissipative"
    joint["slack"] = "false"
    with pytest.raises(ValueError, match="slack"):
        engine_parse(joint)


def test_contact_mode_hazard_sees_the_closed_facet():
    """With the facet closed, the contact and equality modes have the same manifold and modes."""
    import warnings

    circle = str(ROOT / "assets" / "c7t1_circle.xml")
    rates = []
    for facet in ("equality", "contact"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            c = compare(circle, RAMP[:4], facet=facet, options=Options("component", True, "x_xdot", False))
        rates.append(float(c.settings["hazard"].split("growth rate ")[1].split(" ")[0]))
    assert rates[0] == pytest.approx(rates[1], rel=1e-3)
    assert rates[0] == pytest.approx(1198, rel=0.02)  # the reference's rate (MODEL.md §9)


def test_compare_reports_where_the_model_leaves_its_range(capsys):
    """The reference's range checks reach the user of ``compare``: on stderr and in ``--json``, with units."""
    assert main(["compare", DEFAULT, "--json", "--verbose"]) == 0
    out, err = capsys.readouterr()
    objects = json.loads(out)["warnings"]
    notes = [n["text"] for n in objects]
    assert notes and all(f"mjjoint: warning: {line}" in err for line in notes)
    assert any("outside the tested range" in line and " m of its constants" in line for line in notes)
    pll = next(n for n in objects if n["subject"] == "posterior_longitudinal_ligament.y")
    assert pll["kind"] == "untested" and pll["unit"] == "m" and pll["limit"] == 0.0 and pll["value"] < 0.0
    assert pll["time"] == 0.0 and pll["count"] == pll["steps"] == len(RAMP)
    assert main(["compare", DEFAULT]) == 0  # without --verbose: one summary line with a pointer
    err = capsys.readouterr().err
    summary = [ln for ln in err.splitlines() if ln.startswith("mjjoint: warning:")]
    assert summary == [f"mjjoint: warning: the solution leaves the model's range in {len(notes)} ways ("
                       f"{len(notes)} deflections outside their constants' tested ranges), first at t = 0 s; "
                       "details: --verbose or the JSON's warnings"]


@pytest.mark.slow
def test_chain_compare_reports_the_range_per_level(capsys):
    scene = ROOT / "assets" / "c2t1.xml"
    main(["compare", str(scene), "--json"])
    result = json.loads(capsys.readouterr().out)
    levels = result["settings"]["levels"]
    notes = [n["text"] for n in result["warnings"]]
    assert notes and all(line.split(": ")[0] in levels for line in notes)
    assert any(line.startswith("C7-T1: t = 0 s: posterior_longitudinal_ligament") for line in notes)


@pytest.mark.slow
def test_dynamic_warnings_judge_the_table_rows(capsys):
    """The reference of a dynamic comparison is subdivided; its range warnings count the table's rows."""
    main(["compare", DEFAULT, "--mode", "dynamic", "--against", "quasistatic", "--integrator", "Euler", "--timestep",
          "1e-5", "--json"])
    notes = [n["text"] for n in json.loads(capsys.readouterr().out)["warnings"]]
    assert notes and all(line.endswith(f"of {len(RAMP)} steps)") for line in notes)


def test_timestep_only_with_dynamic(capsys):
    assert main(["compare", DEFAULT, "--timestep", "1e-6"]) == 2
    assert "'--timestep'" in capsys.readouterr().err
