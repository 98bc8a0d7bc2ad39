"""Ligaments on the law through failure inside component-model levels: one element model per element (MODEL.md §11,
§18.2), engine against reference.

The circle scene's joint in the component model (slack on), its posterior arch (element 7) on the fitted C7–T1
posterior longitudinal ligament's law through failure and axial by its own ``element_model``; the disc and the other
ligaments keep the component model. Under test_failure_element's history with a 24 N·m flexion peak the arch is
pulled past its failure deflection and kept failed. The axial joint snaps shortly after its ligament fails
(test_failure_element: its peak stops at 12.2 N·m); in the component model the disc's shear components hold the
joint, so the ligament goes 0.55 mm past failure quasi-statically (0.25 mm with the rate factor). The two-level
chain of test_failure_chain, made component-model with both arches axial on their laws (level 1 C7–T1's, level 2
C3–C4's), under a 30 N·m peak: level 1's ligament fails (x_max 2.07 mm against x_f 1.5 mm), level 2's stays intact
(2.18 mm against 2.98 mm).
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
from mjjoint.errors import InputError
from mjjoint.impact.assumptions import scene_assumptions
from mjjoint.model.joint import parse_joint as engine_joint
from mjjoint.resources import CHAIN_DEFAULT, DEFAULT_JOINT, data_path, scene_path
from mjjoint.scene.build import build_spec, scene_xml
from mjjoint.scene.chain import osculating_chain, parse_chain, write_chain_scene
from mjjoint.scene.configure import Options
from mjjoint.scene.export import export_chain, export_joint
from mjjoint_reference import InputError as ReferenceInputError
from mjjoint_reference import Loads, load_joint, load_loads, solve_history
from mjjoint_reference.chain.chain_description import parse_chain as reference_chain
from mjjoint_reference.chain.chain_history import solve_chain_history
from mjjoint_reference.chain.chain_loads import ChainLoads
from mjjoint_reference.law.ligament_law import JOINT_KEYS, damage_factor
from tests.check.test_failure_element import DURATION, FAILING, LAWS, ROW0, history
from tests.helpers import CIRCLE, run_cli

PEAK = 24.0
"""The flexion moment added at the peak [N·m] (single joint)."""
CHAIN_PEAK = 30.0
"""The same for the chain's top vertebra."""
LEVEL_LAWS = ("C7-T1", "C3-C4")
"""The posterior longitudinal ligament law of each chain level's arch."""


def _law(level: str) -> dict:
    law = LAWS["laws"]["posterior_longitudinal"][level]
    return {"kind": "ligament_failure", **{key: law[field] for field, key in JOINT_KEYS.items()}}


def _axial_arch(element: dict, level: str) -> None:
    """The posterior arch on ``level``'s law through failure, axial by its own element model."""
    del element["constants"]
    element.pop("tested_range", None)
    element.update(law=_law(level), element_model="axial")


def mixed_joint(velocity: bool) -> dict:
    """The module docstring's single joint (SI description)."""
    joint = export_joint(mujoco.MjModel.from_xml_path(CIRCLE))
    joint.update(element_model="component", slack=True)
    joint["velocity"]["enabled"] = velocity
    _axial_arch(joint["elements"][FAILING], "C7-T1")
    return joint


def mixed_scene(path, velocity: bool) -> str:
    path.write_text(scene_xml(build_spec(mixed_joint(velocity), ROW0)), encoding="utf-8")
    return str(path)


def options(velocity: bool) -> Options:
    return Options("component", velocity, "dissipative", True)


def chain_loads(rows: int) -> np.ndarray:
    """The single joint's history with the rate factor (0.1 s) and the chain's peak, on the top vertebra."""
    table = history(CHAIN_PEAK, DURATION[True], rows)
    return np.column_stack([table[:, 0], np.zeros((rows, 3)), table[:, 1:]])


def _chain_loads(table: np.ndarray) -> ChainLoads:
    return ChainLoads(table[:, 0], table[:, 1:].reshape(len(table), -1, 3))


def mixed_chain(tmp_path) -> tuple[str, dict]:
    """The module docstring's two-level chain: its scene and its description (SI)."""
    obj = osculating_chain(json.loads(scene_path(CHAIN_DEFAULT).read_text(encoding="utf-8")))
    obj["vertebrae"], obj["levels"] = obj["vertebrae"][:3], obj["levels"][:2]
    loads0 = chain_loads(2)[0, 1:].reshape(2, 3)
    write_chain_scene(parse_chain(obj), tmp_path / "two.xml", loads0)
    desc = export_chain(mujoco.MjModel.from_xml_path(str(tmp_path / "two.xml")))
    desc.update(element_model="component", slack=True,
                velocity={"enabled": True, "scheme": "implicit", "form": "dissipative"})
    for level, law in zip(desc["levels"], LEVEL_LAWS, strict=True):
        for key in ("element_model", "slack", "velocity"):
            level.pop(key, None)
        _axial_arch(level["elements"][FAILING], law)
    path = tmp_path / "mixed.xml"
    write_chain_scene(parse_chain(desc), path, loads0)
    return str(path), desc


@pytest.mark.parametrize("velocity", [False, True])
def test_quasistatic_joint_with_an_axial_failure_ligament_in_the_component_model(tmp_path, velocity):
    """Every quantity within 1e-6 of its range (measured 3.4e-14 without the rate factor, 2.1e-13 with it); the
    arch's law channel is the reference's last (component x, y, then axial); it fails mid-run and stays failed, and the
    engine's x_max is the reference's (the last row's step is not committed yet)."""
    loads = history(PEAK, DURATION[velocity])
    scene = mixed_scene(tmp_path / "mixed.xml", velocity)
    c = compare(scene, loads, options=options(velocity))
    assert c.passed, c.quantities
    assert max(q["max_rel"] for q in c.quantities.values()) <= 1e-6
    assert {"del3_x", "del3_y", "L7", "del7", "P7"} <= set(c.reference)  # each element its own model's columns

    joint = load_joint(mixed_joint(velocity))
    assert joint.element_models == ("component",) * 4 + ("axial",)
    ref = solve_history(joint, Loads.from_arrays(*loads.T))
    assert ref.failure is None and ref.model.law.failing == [8]
    x = np.array([s.law["x"][8] for s in ref.steps])
    law = joint.elements[FAILING].law
    assert x.max() > law.failure_deflection + 0.2e-3
    after = np.maximum.accumulate(x) > law.failure_deflection
    assert after.sum() > 30 and damage_factor(law, x.max())[0] < 0.99
    sim = Scene(scene, options=options(velocity))
    engine_history(sim, loads)
    assert tissue.slots(sim.model, sim.data)[FAILING, tissue.X_MAX] == pytest.approx(x[:-1].max(), rel=1e-9)


@pytest.mark.slow
def test_dynamic_joint_with_an_axial_failure_ligament_in_the_component_model(tmp_path):
    """The history in 0.1 s with C7's mass and inertia and the rate factor (RK4 at 5e-6 s against Radau at rtol
    1e-10): every quantity within 1e-6 of its range, the facet force F8 included (measured 1.1e-7: C7 does not snap,
    so the soft facet constraint's J̇v deviation of MODEL.md §18.1 stays small); the arch fails (x_max 0.27 mm past
    x_f) and both sides end with the same damage state to 1e-6."""
    loads = history(PEAK, DURATION[True], 41)
    scene = mixed_scene(tmp_path / "mixed.xml", True)
    c = compare(scene, loads, mode="dynamic", options=options(True))
    assert c.settings["integrator"] == "RK4" and c.settings["timestep"] == 5e-6
    assert max(q["max_rel"] for q in c.quantities.values()) <= 1e-6, c.quantities
    joint = load_joint(mixed_joint(True))
    ref_x_max = float(c.reference_history.model.law.x_max[8])
    assert ref_x_max > joint.elements[FAILING].law.failure_deflection + 0.2e-3
    sim = c.engine_scene
    engine_x_max = tissue.slots(sim.model, sim.data)[FAILING, tissue.X_MAX]
    assert engine_x_max == pytest.approx(ref_x_max, abs=1e-6 * ref_x_max)


def test_quasistatic_chain_with_axial_failure_ligaments_in_component_levels(tmp_path):
    """Every level's quantities and every vertebra's pose within 1e-6 of range (measured 1.5e-13); level 1's arch
    fails, level 2's stays intact; the engine's damage states are the reference's; a run's statement of its
    assumptions names the elements of their own model."""
    path, desc = mixed_chain(tmp_path)
    loads = chain_loads(81)
    c = compare(path, loads, options=options(True))
    assert c.passed, c.quantities
    assert max(q["max_rel"] for q in c.quantities.values()) <= 1e-6
    chain = reference_chain(desc)
    ref = solve_chain_history(chain, _chain_loads(loads))
    law = ref.model.law
    assert ref.failure is None and law.failing == [16, 17]  # 8 component elements' x and y, then the 2 axial ones
    x = np.array([s.parts["law"]["x"] for s in ref.steps])
    first, second = (chain.levels[k].elements[FAILING].law for k in (0, 1))
    assert law.x_max[16] > first.failure_deflection + 0.5e-3 and law.x_max[17] < second.failure_deflection
    sim = Scene(path, options=options(True))
    lower_neck = next(line for line in scene_assumptions(sim) if line.startswith("lower neck"))
    assert "component element model, of their own: posterior_arch_ligaments axial" in lower_neck  # what a run says
    engine_history(sim, loads)
    slots = tissue.slots(sim.model, sim.data)
    for lv, channel in zip(sim.levels, (16, 17), strict=True):
        assert slots[lv.slots[FAILING], tissue.X_MAX] == pytest.approx(x[:-1, channel].max(), rel=1e-9)


@pytest.mark.slow
def test_dynamic_chain_with_axial_failure_ligaments_in_component_levels(tmp_path):
    """The chain with both vertebrae's mass and inertia (RK4 at 5e-6 s against Radau at rtol 1e-10): every quantity
    within 1e-6 of its range, the levels' facet forces included (measured L1.F8 8.9e-7, L2.F8 5.4e-7, the rest
    ≤ 2.4e-7: the vertebrae do not snap, so the soft facet constraint's J̇v deviation of MODEL.md §18.1 stays below
    the bound). On both sides level 1's arch fails mid-run (0.5 mm past x_f by the recorded rows) and level 2's stays
    intact; its force after failure, g(x_max) of the intact one, is among the quantities within 1e-6, so the two
    damage states agree (the single joint's test compares them directly)."""
    path, desc = mixed_chain(tmp_path)
    loads = chain_loads(41)
    c = compare(path, loads, mode="dynamic", options=options(True))
    assert c.settings["integrator"] == "RK4" and c.settings["timestep"] == 5e-6
    assert max(q["max_rel"] for q in c.quantities.values()) <= 1e-6, c.quantities
    chain = reference_chain(desc)
    first, second = (chain.levels[k].elements[FAILING].law.failure_deflection for k in (0, 1))
    for side in (c.reference, c.engine):
        x = side["L1.del7"]
        assert x.max() > first + 0.5e-3 and np.argmax(np.maximum.accumulate(x) > first) < len(x) // 2
        assert side["L2.del7"].max() < second


def test_an_eq21_ligament_axial_in_a_component_joint_agrees_on_both_sides(tmp_path):
    """An Eq 2.1 element of its own axial model among component ones (the circle joint's A.L.L., element 5): the
    reference's two formulations agree to 1e-9 of range, and the engine (its element evaluated axially by the whole
    law in the plugin: no native spring in a component scene) within 1e-6 of range (measured 1.6e-14)."""
    joint = export_joint(mujoco.MjModel.from_xml_path(CIRCLE))
    joint.update(element_model="component", slack=True)
    joint["velocity"]["enabled"] = False
    joint["elements"][2]["element_model"] = "axial"
    loads = history(8.0, 1.0, 21)
    ref = load_joint(joint)
    full, reduced = (solve_history(ref, Loads.from_arrays(*loads.T), solver=s).columns for s in ("full", "reduced"))
    for name in ("gamma", "x23", "F8", "P5", "L5", "P3_x"):
        assert np.abs(full[name] - reduced[name]).max() <= 1e-9 * np.ptp(full[name]), name
    path = tmp_path / "all_axial.xml"
    path.write_text(scene_xml(build_spec(joint, ROW0)), encoding="utf-8")
    c = compare(str(path), loads, options=options(False))
    assert c.passed and max(q["max_rel"] for q in c.quantities.values()) <= 1e-6


def test_every_element_stating_the_joints_model_changes_nothing():
    """A component joint whose every element states ``"element_model": "component"`` is the joint as it was: the
    reference's results are identical bit for bit (the same channels, in the same order)."""
    joint = json.loads(data_path(DEFAULT_JOINT).read_text(encoding="utf-8"))
    stated = copy.deepcopy(joint)
    for e in stated["elements"]:
        e["element_model"] = "component"
    loads = load_loads(data_path("loads_ramp.csv"), "lb-in-s")
    a, b = (solve_history(load_joint(j), loads).columns for j in (joint, stated))
    for name, column in a.items():
        if "wall" not in name:
            np.testing.assert_array_equal(column, b[name], err_msg=name)


@pytest.mark.parametrize("edit, field, words", [
    (lambda j: j["elements"][2].update(element_model="radial"), "elements[2].element_model", "'axial'"),
    (lambda j: j["elements"][FAILING].update(element_model="component"), "elements[4].element_model", "'axial'"),
    (lambda j: j["elements"][FAILING].pop("element_model"), "element_model", "'axial'"),
])
def test_a_bad_element_model_is_refused_by_both_parsers_naming_the_field(edit, field, words):
    joint = mixed_joint(False)
    edit(joint)
    with pytest.raises(ReferenceInputError) as ref:
        load_joint(joint)
    with pytest.raises(InputError) as eng:
        engine_joint(joint)
    for exc in (ref.value, eng.value):
        assert exc.field == field and words in str(exc)


def test_a_bad_element_model_in_a_chain_exits_2_naming_the_file_and_the_level_field(tmp_path, capsys):
    _, desc = mixed_chain(tmp_path)
    desc["levels"][1]["elements"][FAILING]["element_model"] = "component"
    path = tmp_path / "chain.json"
    path.write_text(json.dumps(desc), encoding="utf-8")
    assert run_cli(["chain", path, "--out", tmp_path / "chain.xml"]) == 2
    err = capsys.readouterr().err
    assert "chain.json" in err and "'levels[1].elements[4].element_model'" in err and "'axial'" in err
    assert not (tmp_path / "chain.xml").exists()
