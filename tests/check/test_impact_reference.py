"""The impact run against the head-neck dynamic reference (mjjoint/check/impact.py, docs/CHAIN.md §8.1)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mjjoint.check.compare import BOUNDS, deviation
from mjjoint.check.impact import (
    bound_for,
    column_floors,
    compare_impact,
    head_neck_description,
    reference_impact,
)
from mjjoint.cli.app import main
from mjjoint.engine.scene import Scene
from mjjoint.errors import ExitCode
from mjjoint.impact.pulse import BaseMotion, read_pulse
from mjjoint.impact.report import NBDL_PULSE
from mjjoint.impact.run import run_impact
from mjjoint.resources import data_path, scene_path
from mjjoint.scene.chain import parse_chain
from mjjoint.scene.head_neck import TWO_JOINT_HEAD, parse_head, write_head_neck_scene
from mjjoint_reference.formats import pulse as reference_pulse
from mjjoint_reference.head_neck import base_motion as reference_motion

#: A gentle 8 ms pulse (≈ 4 g, 1.5° of T1 rotation): the stiff modes it excites stay small, so the reference's
#: Radau needs ≈ 140 steps (about 2 s).
GENTLE = ("# units: t=ms ax=g az=g theta=deg\nt,ax,az,theta\n0,0,0,0\n2,-2,0.5,0.1\n4,-4,1,0.4\n6,-4,1,0.9\n"
          "8,-3,1,1.5\n")


@pytest.fixture()
def gentle(tmp_path):
    path = tmp_path / "gentle.csv"
    path.write_text(GENTLE)
    return path


def test_the_two_base_motions_agree_on_the_shipped_pulse():
    """The engine's and the reference's base motions, written independently, give the same motion of T1 from the
    pulse the one reader gives (its own expectations: tests/impact/test_pulse.py)."""
    path = data_path(NBDL_PULSE)
    engine, reference = read_pulse(path), reference_pulse.read_pulse(path)
    for name in ("t", "ax", "az", "theta"):
        np.testing.assert_array_equal(getattr(engine, name), getattr(reference, name))
    a, b = BaseMotion(engine), reference_motion.BaseMotion(reference)
    for t in np.linspace(0.0, 0.299, 37):
        mj = a.acceleration(t)  # MuJoCo (X anterior, Z superior, about Y); the reference's paper axes (x2 posterior)
        assert (mj[0], mj[1]) == pytest.approx((-b.acceleration(t)[0], b.acceleration(t)[1]), rel=1e-12, abs=1e-9)
        assert mj[2] == pytest.approx(b.angle(t, 2), rel=1e-12, abs=1e-9)
        assert a.rotation(np.array([t]))[0] == pytest.approx(b.angle(t), abs=1e-15)


@pytest.mark.slow
def test_engine_and_reference_agree_on_the_head_neck_scene_and_a_wrong_head_is_found(gentle):
    scene = Scene(str(scene_path("head_neck.xml")))
    engine = run_impact(scene, read_pulse(gentle)).columns
    description = head_neck_description(scene.model)
    assert bound_for(description) == BOUNDS["dynamic_circle"]  # the shipped scene has circular facets
    history = reference_impact(description, gentle, rtol=1e-8)
    assert history.failure is None and len(history.columns["t"]) == 5
    floors = column_floors(description["head"])
    result = compare_impact(engine, history.columns, BOUNDS["dynamic_circle"], floors)
    assert result["pass"], result["worst"]
    assert {"head_rot_deg", "Fz", "My", "L1.F8"} <= set(result["named"])
    assert np.ptp(history.columns["Fz"]) > 50.0  # the pulse loads the neck: the ranges are not noise
    heavier = {**description, "head": {**description["head"], "mass_kg": description["head"]["mass_kg"] * 1.02}}
    wrong = compare_impact(engine, reference_impact(heavier, gentle, rtol=1e-8).columns, BOUNDS["dynamic_circle"],
                           floors)
    assert not wrong["pass"] and wrong["columns"]["Fz"]["relative"] > 10 * BOUNDS["dynamic_circle"]


@pytest.mark.slow
def test_a_short_run_is_judged_on_the_head_s_scales_and_a_heavier_head_still_fails():
    """4 ms of the NBDL pulse: the ranges are ≈ 1 N, so the noise-level differences (1e-4 N of F8, the two static
    starts) are above 1e-4 of the range; against the floors (the head's weight for forces) they are far below it,
    while a 2 % heavier head (0.9 N of static load) is found."""
    scene = Scene(str(scene_path("head_neck.xml")))
    path = data_path(NBDL_PULSE)
    engine = run_impact(scene, read_pulse(path), duration=0.004).columns
    description = head_neck_description(scene.model)
    floors = column_floors(description["head"])
    t_end = float(engine["t"][-1])
    reference = reference_impact(description, path, duration=t_end).columns
    bound = BOUNDS["dynamic_circle"]
    on_range = max(deviation(engine[c], reference[c])[1] for c in reference if c != "t")
    assert on_range > bound  # over the range alone the short run fails
    result = compare_impact(engine, reference, bound, floors)
    assert result["pass"], result["worst"]
    worst = result["worst"]
    assert worst["range"] < worst["range_floor"] and worst["relative"] < 0.1 * bound  # judged on the floor, well in
    assert max(c["max_abs"] for c in result["columns"].values() if c["kind"] == "force") < 1e-3  # N: noise
    heavier = {**description, "head": {**description["head"], "mass_kg": description["head"]["mass_kg"] * 1.02}}
    wrong = compare_impact(engine, reference_impact(heavier, path, duration=t_end).columns, bound, floors)
    assert not wrong["pass"] and wrong["columns"]["Fz"]["relative"] > 10 * bound


@pytest.mark.slow
def test_impact_reference_writes_the_comparison_and_the_description_route_agrees(tmp_path, gentle, capsys):
    """``mjjoint impact --reference`` (the scene's SI export) and ``mjjoint reference --dynamic --pulse`` on the
    shipped lb-in-s description (masses from the literature table) give the same reference history."""
    out = tmp_path / "imp"
    code = main(["impact", str(scene_path("head_neck.xml")), "--pulse", str(gentle), "--reference",
                 "--reference-rtol", "1e-8", "--out", str(out), "--json"])
    info = json.loads(capsys.readouterr().out)
    assert code == ExitCode.OK and info["reference"]["pass"] and info["reference"]["bound"] == 1e-4
    floors = info["reference"]["range_floors"]["values"]
    assert floors["force"] == pytest.approx(4.4955 * 9.80665)  # the shipped head's weight
    assert info["reference"]["columns"]["Fz"]["range_floor"] == floors["force"]
    assert not any(a.startswith("engine only") for a in info["assumptions"])
    assert {"reference.csv", "reference.png"} <= {p.name for p in out.iterdir()}
    assert main(["reference", "--dynamic", "--pulse", str(gentle), str(scene_path("head_neck.json")), "--rtol", "1e-8",
                 "--out", str(tmp_path / "ref.csv")]) == ExitCode.OK

    def table(path):
        lines = [ln for ln in path.read_text().splitlines() if not ln.startswith("#")]
        values = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]])
        return dict(zip(lines[0].split(","), values.T, strict=True))

    a, b = table(tmp_path / "ref.csv"), table(out / "reference.csv")
    assert a.keys() == b.keys()
    for name in a:
        np.testing.assert_allclose(a[name], b[name], rtol=0, atol=1e-8 * max(1.0, float(np.max(np.abs(b[name])))))


def test_reference_pulse_needs_dynamic_and_names_bad_input(tmp_path, gentle, capsys):
    desc = str(scene_path("head_neck.json"))
    assert main(["reference", "--pulse", str(gentle), desc, "--out", str(tmp_path / "r.csv")]) == ExitCode.INPUT
    assert "--dynamic" in capsys.readouterr().err
    bad = tmp_path / "bad.csv"
    bad.write_text(GENTLE.replace("2,-2,", "2,x,"))
    assert main(["reference", "--dynamic", "--pulse", str(bad), desc, "--out", str(tmp_path / "r.csv")]) == \
        ExitCode.INPUT
    err = capsys.readouterr().err
    assert str(bad) in err and "ax (line 4)" in err
    assert not (tmp_path / "r.csv").exists()


@pytest.mark.slow
def test_engine_and_reference_warn_the_same_range_crossings(gentle):
    """The same 4 ms pulse: the engine's impact range warnings (mjjoint/impact/validity.py) and the reference's
    range checks (its own code) name the same crossings, the ligaments' deflections below the tested range's lower
    end 0 at the start included (MODEL.md §5, "Tested range", with the slack rule on)."""
    scene = Scene(str(scene_path("head_neck.xml")))
    engine = run_impact(scene, read_pulse(gentle), duration=0.004)
    history = reference_impact(head_neck_description(scene.model), gentle, duration=0.004)

    def crossings(notes):
        return {(n.kind, n.subject, round(n.time, 9)) for n in notes if hasattr(n, "kind")}

    mine, theirs = crossings(engine.validity.notes), crossings(history.warnings)
    assert mine == theirs
    below = [n for n in engine.validity.notes if n.kind == "untested" and n.value < 0.0]
    assert below and all(n.limit == 0.0 and n.time == 0.0 for n in below)
    assert {n.subject.split(".", 1)[1] for n in below} == {"posterior_longitudinal_ligament.x",
                                                          "posterior_longitudinal_ligament.y",
                                                          "posterior_arch_ligaments.x", "posterior_arch_ligaments.y"}


def _two_joint_scene(tmp_path, chain: str, stiffness: float) -> Scene:
    """A scene of the chain description ``chain`` with the shipped two-joint upper neck, its laws' moments ×
    ``stiffness``."""
    desc = json.loads(scene_path(chain).read_text())
    head = {k: v for k, v in json.loads(data_path(TWO_JOINT_HEAD).read_text()).items() if k != "schema"}
    for joint in ("C0C1", "C1C2"):
        for key in ("flexion_deg_at_Nm", "extension_deg_at_Nm"):
            head["upper_neck"][joint][key] = [[m * stiffness, a] for m, a in head["upper_neck"][joint][key]]
    path = tmp_path / "two_joints.xml"
    write_head_neck_scene(parse_chain(desc), parse_head(head), path)
    return Scene(str(path))


@pytest.mark.slow
def test_engine_and_reference_agree_with_c1_a_body_and_a_wrong_c1_is_found(tmp_path, gentle):
    """The paper's chain with the two-joint upper neck (C1 a body between its two hinges), the laws five times as
    stiff so that both static starts are the one near upright (with the shipped laws this chain also rests 12.6°
    flexed in C1-C2, which the reference's Newton path reaches): the gentle pulse within the bound; C1 twice as
    heavy in the reference is found."""
    scene = _two_joint_scene(tmp_path, "head_neck.json", 5.0)
    engine = run_impact(scene, read_pulse(gentle)).columns
    description = head_neck_description(scene.model)
    assert description["head"]["upper_neck"]["model"] == "two_joints"
    history = reference_impact(description, gentle, rtol=1e-8)
    floors = column_floors(description["head"])
    result = compare_impact(engine, history.columns, BOUNDS["dynamic_circle"], floors)
    assert result["pass"], result["worst"]
    assert {"c0c1_rot_deg", "c1c2_rot_deg", "c0c1_moment", "c1c2_moment"} <= set(result["columns"])
    assert np.ptp(history.columns["c1c2_rot_deg"]) > 0.05 and np.ptp(history.columns["Fz"]) > 50.0
    neck = description["head"]["upper_neck"]
    heavy = {**description, "head": {**description["head"], "upper_neck": {
        **neck, "C1": {**neck["C1"], "mass_kg": 2 * neck["C1"]["mass_kg"]}}}}
    wrong = compare_impact(engine, reference_impact(heavy, gentle, rtol=1e-8).columns, BOUNDS["dynamic_circle"],
                           floors)
    assert not wrong["pass"]


@pytest.mark.slow
def test_the_physiological_neck_on_its_two_joint_upper_neck_agrees_with_the_reference_in_the_nbdl_pulse():
    """The shipped physiological scene: both sides find the same static start (C0-C1 −1.40°, C1-C2 −0.77°, measured;
    −1.51° and −0.82° with its P.L.L.s on Eq 2.1) and the first 10 ms of the NBDL pulse agree within the bound."""
    scene = Scene(str(scene_path("head_neck_physio.xml")))
    path = data_path(NBDL_PULSE)
    engine = run_impact(scene, read_pulse(path), duration=0.01).columns
    description = head_neck_description(scene.model)
    reference = reference_impact(description, path, duration=float(engine["t"][-1])).columns
    for joint, deg in (("c0c1_rot_deg", -1.40), ("c1c2_rot_deg", -0.77)):
        assert engine[joint][0] == pytest.approx(deg, abs=0.01)
        assert abs(engine[joint][0] - reference[joint][0]) < 1e-5
    result = compare_impact(engine, reference, BOUNDS["dynamic_circle"], column_floors(description["head"]))
    assert result["pass"], result["worst"]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["head_neck_physio.xml", "head_neck_muscle.xml"])
def test_the_physiological_necks_agree_with_the_reference_in_the_gentle_pulse(gentle, name):
    """The gentle pulse on the physiological neck (its two-joint upper neck), without and with its muscles: every
    column within the bound (measured 8.1e-6 of range, L2.F8, and 2.0e-6, L1.F8). The acceleration-level columns are
    the rigid facets' at each row (mjjoint/engine/exact_facets.py): MuJoCo's own soft facet forces there are
    1.5e-4 and 1.6e-4 off (head α; MODEL.md §17.4), a constant fraction of J̇q̇ at every time step. (That a wrong
    head or C1 is found: the tests above.)"""
    scene = Scene(str(scene_path(name)))
    engine = run_impact(scene, read_pulse(gentle)).columns
    description = head_neck_description(scene.model)
    history = reference_impact(description, gentle, rtol=1e-8)
    assert history.failure is None
    result = compare_impact(engine, history.columns, BOUNDS["dynamic_circle"], column_floors(description["head"]))
    assert result["pass"], result["worst"]
    assert result["worst"]["relative"] < 0.2 * BOUNDS["dynamic_circle"]
    assert np.ptp(history.columns["head_alpha"]) > 20.0 and np.ptp(history.columns["L1.F8"]) > 20.0  # loaded


@pytest.mark.slow
def test_the_reference_start_continued_from_home_rests_where_newton_from_home_does(monkeypatch):
    """The reference's static start continues from home where Newton's method from home does not converge
    (mjjoint_reference/head_neck/head_neck.py; the muscled neck with its P.L.L.s on their laws needs it at the first
    stage of its start path). On the physiological neck, whose Newton from home converges, a Newton refused at home
    hands over to the continuation, which rests in the same state; refused everywhere, the first failure is raised."""
    from mjjoint_reference.errors import ConvergenceError
    from mjjoint_reference.head_neck import head_neck as hn

    description = head_neck_description(Scene(str(scene_path("head_neck_physio.xml"))).model)
    direct = reference_impact(description, data_path(NBDL_PULSE), duration=0.0).columns
    plain = hn.HeadNeckDynamics._newton

    def refused_at_home(self, z, offset=0.0):
        if np.all(offset == 0.0) and np.array_equal(z[:2], self.model.q0[0, 3:5]):
            raise ConvergenceError(0, 0.0, "refused at home")
        return plain(self, z, offset)

    monkeypatch.setattr(hn.HeadNeckDynamics, "_newton", refused_at_home)
    continued = reference_impact(description, data_path(NBDL_PULSE), duration=0.0).columns
    for key in ("head_rot_deg", "c0c1_rot_deg", "c1c2_rot_deg", "L1.rot_deg", "L6.rot_deg"):
        assert continued[key][0] == pytest.approx(direct[key][0], abs=1e-9), key
    assert abs(direct["c0c1_rot_deg"][0]) > 1.0  # a rest away from home, not home itself

    def refused(self, z, offset=0.0):
        raise ConvergenceError(0, 0.0, "refused")

    monkeypatch.setattr(hn.HeadNeckDynamics, "_newton", refused)
    with pytest.raises(ConvergenceError, match="refused"):
        reference_impact(description, data_path(NBDL_PULSE), duration=0.0)
