"""A chain whose ligament is pulled to failure mid-run, engine against reference (MODEL.md §18.1, docs/CHAIN.md §5).

Two levels of the default chain with their facets' osculating circles (axial, slack, velocity term on), each
posterior arch (element 7) on a fitted posterior longitudinal ligament's law through failure
(``failure_laws.json``): level 1 on C7–T1's (242.9 N at 1.5 mm), level 2 on C3–C4's (401 N at 2.98 mm), so that one
level fails while the other stays intact. The single joint's history of ``test_failure_element`` on the top
vertebra, in 0.1 s (peak 16 N·m over row 0): level 1's ligament fails during the hold, where its strain rate and
with it its rate factor fall, is unloaded and reloaded failed; level 2's stays below its failure deflection.
"""

from __future__ import annotations

import copy
import json

import mujoco
import numpy as np
import pytest

from mjjoint.check.compare import compare
from mjjoint.engine import state as tissue
from mjjoint.engine.quasistatic import solve_history as engine_history
from mjjoint.engine.scene import Scene
from mjjoint.impact.validity import ValidityTracker
from mjjoint.resources import CHAIN_DEFAULT, scene_path
from mjjoint.scene.chain import osculating_chain, parse_chain, write_chain_scene
from mjjoint.scene.configure import Options
from mjjoint.scene.export import export_chain, export_joint
from mjjoint_reference import Loads, load_joint, solve_history
from mjjoint_reference.chain.chain_description import parse_chain as reference_chain
from mjjoint_reference.chain.chain_history import solve_chain_history
from mjjoint_reference.chain.chain_loads import ChainLoads
from mjjoint_reference.chain.chain_stack import stacked_chain
from mjjoint_reference.law.ligament_law import JOINT_KEYS, damage_factor
from tests.check.test_failure_element import DURATION, LAWS, PEAK, failure_scene, history
from tests.helpers import run_cli

FAILING = {0: "C7-T1", 1: "C3-C4"}
"""Per level, whose posterior longitudinal ligament law its posterior arch (element 7) follows."""
ARCH = 4
"""The posterior arch's rank among a level's elements (id 7)."""
OPTIONS = Options("axial", True, "dissipative", True)


def _failure_law(level: str) -> dict:
    law = LAWS["laws"]["posterior_longitudinal"][level]
    return {"kind": "ligament_failure", **{key: law[field] for field, key in JOINT_KEYS.items()}}


def failure_chain(tmp_path) -> tuple[str, dict]:
    """The two-level chain of the module docstring: its scene and its description (SI)."""
    obj = osculating_chain(json.loads(scene_path(CHAIN_DEFAULT).read_text(encoding="utf-8")))
    obj["vertebrae"], obj["levels"] = obj["vertebrae"][:3], obj["levels"][:2]
    loads0 = chain_history()[0, 1:].reshape(2, 3)  # the history's row 0: the scene's home is its section 5.1 state
    write_chain_scene(parse_chain(obj), tmp_path / "two.xml", loads0)
    desc = export_chain(mujoco.MjModel.from_xml_path(str(tmp_path / "two.xml")))
    desc.update(element_model="axial", slack=True, velocity={"enabled": True, "scheme": "implicit",
                                                              "form": "dissipative"})
    for k, level in enumerate(desc["levels"]):
        for key in ("element_model", "slack", "velocity"):
            level.pop(key, None)
        arch = level["elements"][ARCH]
        assert arch["id"] == 7
        del arch["constants"]
        arch.pop("tested_range", None)
        arch["law"] = _failure_law(FAILING[k])
    path = tmp_path / "fail.xml"
    write_chain_scene(parse_chain(desc), path, loads0)
    return str(path), desc


def chain_history(rows: int = 81) -> np.ndarray:
    """``test_failure_element``'s history (with the rate factor: 0.1 s, peak 16 N·m) on the top vertebra."""
    table = history(PEAK[True], DURATION[True], rows)
    return np.column_stack([table[:, 0], np.zeros((rows, 3)), table[:, 1:]])


def _chain_loads(table: np.ndarray) -> ChainLoads:
    return ChainLoads(table[:, 0], table[:, 1:].reshape(len(table), -1, 3))


def _failure_deflection(desc: dict) -> float:
    """Level 1's posterior arch's failure deflection [m]."""
    return reference_chain(desc).levels[0].elements[ARCH].law.failure_deflection


def _arch(columns: dict, level: int) -> np.ndarray:
    return columns[f"L{level}.del7"]


def test_chain_accepts_laws_through_failure_and_keeps_each_levels_damage(tmp_path):
    """The reference's chain carries each level's damage state: level 1's ligament is pulled past failure (x_max
    0.6 mm past x_f) and keeps g(x_max) < 0.95 to the end; level 2's never reaches its failure deflection."""
    _, desc = failure_chain(tmp_path)
    chain = reference_chain(desc)
    ref = solve_chain_history(chain, _chain_loads(chain_history()))
    assert ref.failure is None
    law = ref.model.law
    assert law.failing == [ARCH, 5 + ARCH]
    x = np.array([s.parts["law"]["x"] for s in ref.steps])
    np.testing.assert_array_equal(law.x_max, x.max(axis=0).clip(min=0.0))
    first, second = (chain.levels[k].elements[ARCH].law for k in (0, 1))
    assert law.x_max[ARCH] > first.failure_deflection + 0.5e-3
    assert damage_factor(first, law.x_max[ARCH])[0] < 0.95
    assert law.x_max[5 + ARCH] < second.failure_deflection
    after = np.maximum.accumulate(x[:, ARCH]) > first.failure_deflection
    assert after.sum() > 40  # failed mid-run: more than half the rows carry the damage


def test_one_level_chain_with_a_law_through_failure_is_the_single_joint(tmp_path):
    """The reference's chain solver and its single-joint solver on the same joint through failure (the circle joint,
    its posterior arch on C7–T1's law, test_failure_element's quasi-static history): the same rotations, contacts
    and ligament forces to 1e-9 of their range (two solvers, one damage rule)."""
    joint = export_joint(mujoco.MjModel.from_xml_path(failure_scene(tmp_path / "one.xml", velocity=False)))
    loads = history(PEAK[False], DURATION[False])
    single = solve_history(load_joint(joint), Loads.from_arrays(*loads.T))
    chain = solve_chain_history(reference_chain(stacked_chain(copy.deepcopy(joint), ["T1", "C7"])),
                                _chain_loads(loads))
    assert single.failure is None and chain.failure is None
    s, c = single.columns, chain.columns
    assert s["del7"].max() > single.model.law.failure[ARCH].failure_deflection + 0.2e-3
    for name in ("gamma", "x23", "x32", "F8", "P7", "del7"):
        assert np.abs(c[f"L1.{name}"] - s[name]).max() <= 1e-9 * np.ptp(s[name]), name


def test_quasistatic_chain_engine_and_reference_agree_through_failure_within_1e_6(tmp_path):
    """Every level's quantities and every vertebra's pose within 1e-6 of range (measured 2.2e-12); the engine's
    damage states are the reference's (the last row's step is not committed yet)."""
    path, desc = failure_chain(tmp_path)
    loads = chain_history()
    c = compare(path, loads, options=OPTIONS)
    assert c.passed, c.quantities
    assert max(q["max_rel"] for q in c.quantities.values()) <= 1e-6
    assert _arch(c.reference, 1).max() > _failure_deflection(desc) + 0.5e-3
    sim = Scene(path, options=OPTIONS)
    engine_history(sim, loads)
    slots = tissue.slots(sim.model, sim.data)
    for level, lv in enumerate(sim.levels, start=1):
        assert slots[lv.slots[ARCH], tissue.X_MAX] == pytest.approx(_arch(c.reference, level)[:-1].max(), rel=1e-9)


@pytest.mark.slow
def test_dynamic_chain_engine_and_reference_agree_through_failure(tmp_path):
    """The same history with both vertebrae's mass and inertia (RK4 at 5e-6 s against Radau at rtol 1e-10): level
    1's ligament fails while the moment holds and stays failed; both sides end with the same damage state to 1e-6
    (level 2's stays below failure on both sides). Every quantity within 1e-6 of its range (measured 8.0e-7) but
    the levels' facet forces (L1.F8 2.8e-5, L2.F8 2.2e-5; bound 5e-5): the engine's soft facet constraint, whose
    force error grows with the square of the motion (MODEL.md §18.1), so level 1's four largest are at the four rows
    where its vertebra turns fastest."""
    path, desc = failure_chain(tmp_path)
    loads = chain_history(41)
    c = compare(path, loads, mode="dynamic", options=OPTIONS)
    assert c.settings["integrator"] == "RK4" and c.settings["timestep"] == 5e-6
    worst = {k: q["max_rel"] for k, q in c.quantities.items()}
    assert max(worst.pop(f"L{k}.F8") for k in (1, 2)) <= 5e-5
    assert max(worst.values()) <= 1e-6, worst
    deviation = np.abs(c.engine["L1.F8"] - c.reference["L1.F8"])
    assert set(np.argsort(-deviation)[:4]) == set(np.argsort(-np.abs(c.reference["V1.theta_dot"]))[:4])
    x_max = c.reference_history.model.law.x_max
    assert x_max[ARCH] > _failure_deflection(desc) + 0.5e-3
    sim = c.engine_scene
    slots = tissue.slots(sim.model, sim.data)
    first, second = (slots[lv.slots[ARCH], tissue.X_MAX] for lv in sim.levels)
    assert first == pytest.approx(x_max[ARCH], abs=1e-6 * x_max[ARCH])
    # below its failure deflection the reference commits row ends only (the damage factor is 1 there, MODEL.md §18.1)
    intact = reference_chain(desc).levels[1].elements[ARCH].law.failure_deflection
    assert x_max[5 + ARCH] <= second < intact


def test_a_ligament_past_its_failure_deflection_ends_the_validity_horizon(tmp_path):
    """The impact runs' validity tracker (mjjoint.impact.validity) on the chain: a ligament on the law through failure
    has no rising branch to leave and no tested range (it is fitted to failure); its failure deflection passed is a
    failure the model describes, kind ``failed``, which ends the horizon. Rows judged: before level 1's ligament fails
    (row 19, x 1.2 mm) and during the hold (row 29, past its 1.5 mm)."""
    path, _ = failure_chain(tmp_path)
    loads = chain_history()
    sim = Scene(path, options=OPTIONS)
    tracker = ValidityTracker(sim)
    for rows in (loads[:20], loads[:30]):
        engine_history(sim, rows)
        tracker.observe(float(rows[-1, 0]), sim.states())
    v = tracker.validity()
    failed = [n for n in v.notes if n.kind == "failed"]
    assert [n.subject for n in failed] == [f"{sim.chain.level_names[0]}.posterior_arch_ligaments"]
    assert failed[0].limit == pytest.approx(1.5e-3) and failed[0].value > 2e-3
    assert v.valid_until == pytest.approx(loads[29, 0]) and v.limited_by() is failed[0]


@pytest.mark.parametrize("edit, field, words", [
    (lambda d: d.update(element_model="component"), "levels[0].element_model", "'axial'"),
    (lambda d: d["levels"][0]["elements"][ARCH]["law"].update(failure=1e-4), "levels[0].elements[4].law.failure",
     "failure before yield"),
    (lambda d: d["levels"][1]["elements"][ARCH].update(initial_force=1000.0), "levels[1].elements[4].initial_force",
     "below the law's failure force"),
])
def test_a_bad_law_in_a_chain_exits_2_naming_the_file_and_the_level_field(tmp_path, capsys, edit, field, words):
    _, desc = failure_chain(tmp_path)
    edit(desc)
    path = tmp_path / "chain.json"
    path.write_text(json.dumps(desc), encoding="utf-8")
    assert run_cli(["chain", path, "--out", tmp_path / "chain.xml"]) == 2
    err = capsys.readouterr().err
    assert "chain.json" in err and f"'{field}'" in err and words in err
    assert not (tmp_path / "chain.xml").exists()
