"""A joint whose ligament is pulled through yield to failure mid-run, engine against reference (MODEL.md §18).

The circle scene's joint (axial, slack), its posterior arch (element 7) on the fitted C7–T1 posterior longitudinal
ligament's law through failure (``failure_laws.json``), under a flexion moment that pulls it past its failure
deflection, holds, unloads to the start, reloads to 85 % of the peak, holds and unloads again. In load control the
joint snaps (a limit point) shortly after the ligament's failure, so the peak stops just below it: the ligament is
failed there (``x_max`` past ``x_f``) and carries ``g(x_max) < 1`` of its intact force for the rest of the run.
"""

from __future__ import annotations

import json
from pathlib import Path

import mujoco
import numpy as np
import pytest

from mjjoint.check.compare import compare
from mjjoint.engine import state as tissue
from mjjoint.engine.quasistatic import solve_history as engine_history
from mjjoint.engine.scene import Scene
from mjjoint.scene.build import build_spec, scene_xml
from mjjoint.scene.configure import Options
from mjjoint.scene.export import export_joint
from mjjoint_reference import Loads, load_joint, solve_history
from mjjoint_reference.law.ligament_law import JOINT_KEYS, damage_factor, envelope
from tests.helpers import CIRCLE, DATA

LAWS = json.loads((DATA / "validation" / "mattucci_ligaments" / "failure_laws.json").read_text(encoding="utf-8"))
FAILING = 4
"""The posterior arch's rank among the elements (id 7)."""
ROW0 = (0.0, -53.3787, 0.9039)
"""The shipped ramp's row 0 in SI (F23 = −12 lb, M3 = 8 lb·in): the section 5.1 state."""
PEAK = {False: 12.17, True: 16.0}
"""The flexion moment added at the peak [N·m], per velocity switch: without the rate factor the largest that the
joint holds quasi-statically (at 12.2 N·m its ligament's failure makes it snap); with it (the history in 0.1 s, the
ligament stretched at up to about 1 /s) the ligament is stronger while it is pulled and fails during the hold, where
its rate falls and its force with it."""
DURATION = {False: 1.0, True: 0.1}


def failure_scene(path, velocity: bool = False) -> str:
    """The circle scene's joint with the posterior arch on the law through failure, built to ``path``."""
    joint = export_joint(mujoco.MjModel.from_xml_path(CIRCLE))
    joint.update(element_model="axial", slack=True)
    joint["velocity"]["enabled"] = velocity
    law = LAWS["laws"]["posterior_longitudinal"]["C7-T1"]
    element = joint["elements"][FAILING]
    del element["constants"]
    element.pop("tested_range", None)
    element["law"] = {"kind": "ligament_failure", **{key: law[field] for field, key in JOINT_KEYS.items()}}
    path.write_text(scene_xml(build_spec(joint, ROW0)), encoding="utf-8")
    return str(path)


def history(peak: float, duration: float, rows: int = 81) -> np.ndarray:
    """Rows ``t, F13, F23, M3`` (SI): ramp to ``peak`` [N·m] above row 0, hold, unload, reload to 85 %, hold,
    unload, in ``duration`` [s]."""
    t = np.linspace(0.0, duration, rows)
    shape = np.interp(t / duration, [0, 0.3, 0.35, 0.6, 0.85, 0.9, 1.0], [0, 1, 1, 0, 0.85, 0.85, 0])
    return np.column_stack([t, np.zeros_like(t), np.full_like(t, ROW0[1]), ROW0[2] + peak * shape])


@pytest.mark.parametrize("velocity", [False, True])
def test_quasistatic_engine_and_reference_agree_through_failure_within_1e_6(tmp_path, velocity):
    """Every quantity within 1e-6 of its range (measured 3.5e-13 without the rate factor, 4.1e-13 with it); the
    ligament failed (x_max past x_f) and stays failed: unloaded and reloaded it carries g(x_max) E(x), not E(x)."""
    loads = history(PEAK[velocity], DURATION[velocity])
    scene = failure_scene(tmp_path / "fail.xml", velocity)
    c = compare(scene, loads, options=Options("axial", velocity, "dissipative", True))
    assert c.passed, c.quantities
    assert max(q["max_rel"] for q in c.quantities.values()) <= 1e-6

    joint = load_joint(export_joint(mujoco.MjModel.from_xml_path(scene)))
    ref = solve_history(joint, Loads.from_arrays(*loads.T))
    assert ref.failure is None
    law = joint.elements[FAILING].law
    x = np.array([s.law["x"][FAILING] for s in ref.steps])
    force = np.array([s.law["P"][FAILING] for s in ref.steps])
    x_max = np.maximum.accumulate(x)
    assert x.max() > law.failure_deflection + 0.2e-3  # pulled 0.25 mm past failure
    g = damage_factor(law, x_max)[0]
    after = x_max > law.failure_deflection
    assert after.sum() > 40 and g[-1] < 0.99  # failed mid-run, damage kept to the end
    if not velocity:  # quasi-static law: the force is the damaged envelope wherever the ligament failed
        assert np.allclose(force, g * envelope(law, x)[0], rtol=1e-12, atol=1e-9)
        intact = envelope(law, x[after])[0]
        assert np.all(force[after] < (1.0 - 5e-3) * intact)  # not the intact ligament's force

    sim = Scene(scene, options=Options("axial", velocity, "dissipative", True))
    engine_history(sim, loads)
    engine_x_max = tissue.slots(sim.model, sim.data)[FAILING, tissue.X_MAX]
    assert engine_x_max == pytest.approx(x[:-1].max(), rel=1e-9)  # the last row's step is not committed yet


@pytest.mark.slow
def test_dynamic_engine_and_reference_agree_through_failure(tmp_path):
    """The same history in 0.1 s, C7 with its mass and inertia (RK4 at 5e-6 s against Radau at rtol 1e-10): the
    ligament fails while the moment holds (C7 snaps forward, x to 2.1 mm, 0.6 mm past x_f) and stays failed
    through the unloading and the reloading. The damage state is carried by the engine as x_max over its accepted
    steps (committed at the first evaluation after each step) and by the reference exactly (terminal events at the
    deflection's peaks, MODEL.md §18); both end with the same x_max to 1e-6. Every quantity within 1e-6 of its range
    (measured: x32 5.8e-7, f4 4.2e-7, the rest ≤ 1.6e-7) but the facet force F8, 7.1e-6 (bound 1e-5): the engine's
    soft facet constraint (MODEL.md §18.1). Its four largest deviations are at the four rows where C7 moves fastest
    (the snaps back after the failed ligament lets go), and with the constraint's damping ratio 2 instead of 1 it
    falls to 2.8e-6 while every other quantity stays within 1e-5."""
    loads = history(PEAK[True], DURATION[True], 41)
    scene = failure_scene(tmp_path / "fail.xml", velocity=True)
    options = Options("axial", True, "dissipative", True)
    c = compare(scene, loads, mode="dynamic", options=options)
    assert c.settings["integrator"] == "RK4" and c.settings["timestep"] == 5e-6
    worst = {k: q["max_rel"] for k, q in c.quantities.items()}
    f8 = worst.pop("F8")
    assert f8 <= 1e-5
    assert max(worst.values()) <= 1e-6, worst
    deviation = np.abs(c.engine["F8"] - c.reference["F8"])
    fastest = np.argsort(-np.abs(c.reference["gamma_dot"]))[:4]
    assert set(np.argsort(-deviation)[:4]) == set(fastest)
    damped = tmp_path / "damped.xml"  # the facet equality's solref (2 dt, 1) -> (2 dt, 2): run_dynamic keeps the ratio
    damped.write_text(Path(scene).read_text(encoding="utf-8").replace('solref="2e-05"', 'solref="2e-05 2"'),
                      encoding="utf-8")
    c2 = compare(str(damped), loads, mode="dynamic", options=options)
    assert c2.quantities["F8"]["max_rel"] < 0.5 * f8
    assert max(q["max_rel"] for q in c2.quantities.values()) <= 1e-5

    joint = load_joint(export_joint(mujoco.MjModel.from_xml_path(scene)))
    ref = c.reference_history
    law = joint.elements[FAILING].law
    x = np.array([s.law["x"][FAILING] for s in ref.steps])
    ref_x_max = float(ref.model.law.x_max[FAILING])
    assert ref_x_max >= x.max() and ref_x_max > law.failure_deflection + 0.5e-3
    assert damage_factor(law, ref_x_max)[0] < 0.95  # failed, and kept to the end: the last rows are unloaded
    sim = c.engine_scene
    engine_x_max = tissue.slots(sim.model, sim.data)[FAILING, tissue.X_MAX]
    assert engine_x_max == pytest.approx(ref_x_max, abs=1e-6 * ref_x_max)
