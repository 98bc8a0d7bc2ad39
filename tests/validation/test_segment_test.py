"""``mjjoint segment-test``: the segment protocol on a joint or on a chain's levels (mjjoint/validation/levels.py)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mjjoint.cli.app import main
from mjjoint.errors import ExitCode
from mjjoint.resources import data_path
from mjjoint.validation.failure_laws import LAWS_FILE
from mjjoint.validation.levels import level_joint, subjects
from mjjoint.validation.segment import MOMENT_STEP_NM, moment_grid
from mjjoint_reference import parse_joint as reference_joint
from mjjoint_reference.chain.chain_description import parse_chain
from mjjoint_reference.chain.chain_stack import stacked_levels

PHYSIOLOGICAL = data_path("c7t1_physiological.json")


def _json(capsys, argv):
    rc = main(argv)
    return rc, json.loads(capsys.readouterr().out)


def test_moment_grid_adds_requested_moments_to_the_steps():
    assert np.array_equal(moment_grid(), np.arange(29) * MOMENT_STEP_NM)  # the validate protocol's rows, unchanged
    g = moment_grid((1.0, 1.3, 2.0))
    assert g[-1] == 2.0 and 1.3 in g and np.all(np.diff(g) > 0) and g.size == 18


@pytest.mark.slow
def test_single_joint_points_carry_roles_and_agree_with_validate(capsys):
    rc, doc = _json(capsys, ["segment-test", str(PHYSIOLOGICAL), "--moments", "2,3.5", "--json"])
    assert rc == ExitCode.OK and doc["model"] == "c7t1_physiological.json"
    assert doc["protocol"]["preload_N"] == 50.0 and doc["protocol"]["moments_Nm"] == [2.0, 3.5]
    pts = {(p["direction"], p["moment_Nm"]): p for p in doc["results"]}
    assert set(pts) == {(d, m) for d in ("flexion", "extension") for m in (2.0, 3.5)}
    # the joint names nightingale_c7t1_flexion in its calibration: flexion fitted, extension a prediction
    assert {p["role"] for (d, _), p in pts.items() if d == "flexion"} == {"fitted"}
    assert {p["role"] for (d, _), p in pts.items() if d == "extension"} == {"prediction"}
    # docs/VALIDATION.md §4's numbers of the same protocol (validate): 5.16, 7.49, 3.70, 6.71 deg
    for key, want in {("flexion", 2.0): 5.16, ("flexion", 3.5): 7.49, ("extension", 2.0): 3.70,
                      ("extension", 3.5): 6.71}.items():
        p = pts[key]
        assert p["level"] == "C7-T1" and p["rotation_deg"] == pytest.approx(want, abs=0.006)
        assert p["rotation_deg"] > 0 and p["engine_vs_reference"] < 1e-6 and p["inside"] and p["n"] >= 8
        assert p["z"] == pytest.approx((p["rotation_deg"] - p["mean"]) / p["sd"])


def test_a_level_cut_from_a_chain_is_the_joint_it_was_built_from(tmp_path):
    joint = json.loads(PHYSIOLOGICAL.read_text())
    base = {k: v for k, v in joint.items() if k not in ("description", "calibration")}
    chain = stacked_levels([base, base], ["T1", "C7", "C6"], units=joint["units"])
    path = tmp_path / "chain.json"
    path.write_text(json.dumps(chain))
    kind, found = subjects(path, ["C6-C7"])
    assert kind == "chain" and [s.level for s in found] == ["C6-C7"]
    cut = reference_joint(found[0].joint)
    built = parse_chain(chain).levels[1]  # the reference's own chain parser
    for name in ("alpha", "t1_facet_origin", "c7_load_point"):
        assert np.allclose(getattr(cut, name), getattr(built, name), rtol=0, atol=0)
    assert [e.constants for e in cut.elements] == [e.constants for e in built.elements]
    assert found[0].joint == level_joint(chain, 1)


@pytest.mark.slow
def test_chain_level_runs_and_the_figure_is_written(tmp_path, capsys):
    out = tmp_path / "out"
    rc = main(["segment-test", "assets/head_neck_physio.json", "--level", "C5-C6", "--moments", "2",
               "--direction", "flexion", "--out", str(out)])
    text = capsys.readouterr().out
    assert rc == ExitCode.OK and "C5-C6" in text
    doc = json.loads((out / "segment_test.json").read_text())
    [p] = doc["results"]
    assert p["level"] == "C5-C6" and p["direction"] == "flexion" and p["n"] == 12 and p["role"] != "no data"
    assert (out / "segment_C5-C6.png").stat().st_size > 1000 and (out / "table.txt").is_file()


@pytest.mark.slow
def test_a_chain_scene_cannot_say_what_was_fitted(capsys):
    rc, doc = _json(capsys, ["segment-test", "assets/head_neck_physio.xml", "--level", "C4-C5", "--moments", "2",
                             "--direction", "extension", "--json"])
    [p] = doc["results"]
    assert rc == ExitCode.OK and p["role"] == "unknown" and p["n"] == 12 and p["engine_vs_reference"] < 1e-6
    rc, doc = _json(capsys, ["segment-test", "assets/head_neck_physio.json", "--level", "C4-C5", "--moments", "2",
                             "--direction", "extension", "--json"])
    assert doc["results"][0]["role"] == "prediction"
    assert doc["results"][0]["rotation_deg"] == pytest.approx(p["rotation_deg"], rel=1e-9)  # the same level


@pytest.mark.parametrize("argv, field", [
    (["--level", "C9-C8"], "--level"),
    (["--moments", "1,-2"], "--moments"),
    (["--moments", "1,two"], "--moments"),
    (["--moments", "1,,2"], "--moments"),
    (["--preload", "-5"], "--preload"),
])
def test_bad_input_is_exit_2_naming_the_field(argv, field, capsys):
    rc = main(["segment-test", "assets/head_neck_physio.json", *argv])
    err = capsys.readouterr().err
    assert rc == ExitCode.INPUT and f"'{field}'" in err and "Traceback" not in err


def test_a_single_joint_has_only_its_own_level(capsys):
    rc = main(["segment-test", str(PHYSIOLOGICAL), "--level", "C4-C5"])
    assert rc == ExitCode.INPUT and "C7-T1" in capsys.readouterr().err


@pytest.mark.slow
def test_the_per_level_neck_meets_issue_24s_acceptance(capsys):
    """Every level C3-C4 ... C7-T1: every point judged (>= 3 specimens) at 1.5, 2 and 3.5 N m, every prediction
    inside the specimens' range, mean |z| of the predictions <= 1, the engine within 1e-6 of the reference."""
    judged = []
    for level in ("C3-C4", "C4-C5", "C5-C6", "C6-C7", "C7-T1"):
        rc, doc = _json(capsys, ["segment-test", "assets/head_neck_physio.json", "--level", level,
                                 "--moments", "1.5,2,3.5", "--json"])
        assert rc == ExitCode.OK
        assert all(p["role"] in ("fitted", "prediction") and p["n"] >= 3 for p in doc["results"])
        assert {p["role"] for p in doc["results"] if p["direction"] == "extension"} == {"prediction"}
        assert all(p["engine_vs_reference"] <= 1e-6 for p in doc["results"])
        judged += doc["results"]
    pred = [p for p in judged if p["role"] == "prediction"]
    assert len(judged) == 30 and len(pred) == 15 and all(p["inside"] for p in pred)
    assert np.mean([abs(p["z"]) for p in pred]) <= 1.0  # measured 0.47


@pytest.mark.slow
def test_validate_judges_every_level_of_the_neck(capsys):
    rc, doc = _json(capsys, ["validate", "assets/head_neck_physio.json", "--json"])
    judged = {c["name"].split()[1] for c in doc["comparisons"] if c["role"] in ("fitted", "prediction")}
    assert judged == {"C3-C4", "C4-C5", "C5-C6", "C6-C7", "C7-T1"}  # C2-C3: no data, informative only
    assert {c["name"].split()[1] for c in doc["informative"]} == {"C2-C3"}
    elements = [c for c in doc["comparisons"] if c["name"].startswith("element")]
    # the levels' own Mattucci corridors where 3 specimens give one: C3-C4 A.L.L., P.L.L., capsules; C5-C6 P.L.L.,
    # capsules; C7-T1 all four groups
    assert {" ".join(c["name"].split()[1:3]) for c in elements} == {
        "C3-C4 anterior_longitudinal_ligament", "C3-C4 posterior_longitudinal_ligament", "C3-C4 capsular_ligaments",
        "C5-C6 posterior_longitudinal_ligament", "C5-C6 capsular_ligaments", "C7-T1 anterior_longitudinal_ligament",
        "C7-T1 posterior_longitudinal_ligament", "C7-T1 posterior_arch_ligaments", "C7-T1 capsular_ligaments"}
    assert {c["role"] for c in elements} == {"fitted"}
    # the P.L.L.s on their laws through failure, judged up to failure and at their failure point on the ARCGen
    # corridor of the level's full curves (C3-C4, C5-C6, C7-T1: the levels with 3 of them); the other groups' Eq 2.1
    # laws on the level's "No Failure" corridor at fixed deflections
    laws = json.loads(data_path(LAWS_FILE).read_text())["laws"]["posterior_longitudinal"]
    through = [c for c in elements if "(law through failure, ARCGen corridor)" in c["name"]]
    assert {c["name"].split()[1] for c in through} == {"C3-C4", "C5-C6", "C7-T1"}
    assert len(through) == sum(laws[lv]["check"]["arcgen_corridor"]["points"] for lv in ("C3-C4", "C5-C6", "C7-T1"))
    assert sum("at its failure point" in c["name"] for c in through) == 3
    assert len(elements) == 104 + len(through)  # measured: 104 Eq 2.1 points (51 of the capsules) + 28
    # where a law leaves the curves' range at fixed deflections (MODEL.md §18: C7-T1 at its failure point, C3-C4 at
    # 1.75 and 2.75 mm) a note says so; it is not judged
    for level, law in laws.items():
        for mm in law["check"]["corridor"]["outside_at_mm"]:
            assert any(n.startswith(f"element {level} posterior_longitudinal_ligament") and f"{mm:.2f} mm" in n
                       for n in doc["notes"]), (level, mm)
    assert all(c["inside"] for c in doc["comparisons"])
    assert "ARCGen 1 SD corridor" in doc["protocol"]["elements"]
    assert rc == ExitCode.OK and doc["verdict"] == "PASS" and doc["counts"]["inside"] == 42 + len(elements)


def test_a_moment_the_solver_does_not_reach_is_not_computed_exit_3(capsys):
    """The paper's joint stops before 3.5 N m in extension (docs/VALIDATION.md §4): no value, not 'outside'."""
    rc = main(["segment-test", str(data_path("c7t1_paper.json")), "--direction", "extension", "--moments", "2,3.5"])
    out = capsys.readouterr().out
    assert rc == ExitCode.NO_CONVERGENCE and "not computed" in out and "reference stopped" in out
    assert "N m) did not converge" in out  # the step named by its moment
