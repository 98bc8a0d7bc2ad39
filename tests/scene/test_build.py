"""Scenes: compile cleanly, export the joint exactly, regenerate, reject bad scenes."""

import copy
import json
from pathlib import Path

import mujoco
import numpy as np
import pytest

from mjjoint import units
from mjjoint.engine.scene import Scene
from mjjoint.errors import InputError
from mjjoint.model.inertials import Inertial
from mjjoint.model.joint import parse_joint
from mjjoint.resources import scene_path
from mjjoint.scene.assets import SHIPPED_SCENES, write_assets
from mjjoint.scene.build import build_spec, scene_xml
from mjjoint.scene.export import export_joint
from mjjoint.scene.facets import osculating_joint
from mjjoint.scene.params import SceneError
from mjjoint_reference import Loads, load_joint, solve_history
from tests.helpers import DATA, ROOT
from tests.same_meaning import assert_same_arrays, assert_same_file

SCENES = {"c7t1.xml": "c7t1_paper.json", "c7t1_alpha35.xml": "c7t1_paper_m35.json",
          "c7t1_circle.xml": "c7t1_paper.json"}
LOADS0 = tuple(units.loads([[0.0, 0.0, -12.0, 8.0]], "lb-in-s", "N-m-s")[0, 1:])
RAMP_ROWS = units.loads([[0.0, 0.0, -12.0, 8.0], [0.1, 0.0, -30.0, 60.0], [0.2, 0.0, -50.0, 120.0]],
                        "lb-in-s", "N-m-s")


def _joint(scene: str) -> dict:
    j = json.loads((DATA / SCENES[scene]).read_text())
    return osculating_joint(j) if "circle" in scene else j


@pytest.mark.parametrize("scene", sorted(SCENES))
def test_scene_compiles_and_steps_without_warnings(scene):
    m = mujoco.MjModel.from_xml_path(str(ROOT / "assets" / scene))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    assert m.opt.gravity.tolist() == [0.0, 0.0, 0.0]
    for _ in range(int(0.1 / m.opt.timestep)):
        mujoco.mj_step(m, d)
    assert all(w.number == 0 for w in d.warning)
    assert np.all(np.isfinite(d.qpos))


@pytest.mark.parametrize("scene", sorted(SCENES))
def test_export_reproduces_the_joint(scene):
    m = mujoco.MjModel.from_xml_path(str(ROOT / "assets" / scene))
    a, b = parse_joint(_joint(scene)), parse_joint(export_joint(m))
    assert (a.alpha, a.t1_facet, a.c7_facet, a.x23, a.x32) == (b.alpha, b.t1_facet, b.c7_facet, b.x23, b.x32)
    assert np.allclose(a.t1_facet_origin, b.t1_facet_origin, rtol=0, atol=1e-17)
    for ea, eb in zip(a.elements, b.elements, strict=True):
        assert (ea.id, ea.name, ea.kind, ea.constants, ea.initial_force) == \
            (eb.id, eb.name, eb.kind, eb.constants, eb.initial_force)
        np.testing.assert_allclose(ea.c7_point, eb.c7_point, rtol=0, atol=1e-17)
        np.testing.assert_allclose(ea.t1_point, eb.t1_point, rtol=0, atol=0)


@pytest.mark.versions
@pytest.mark.parametrize("scene", sorted(SCENES))
def test_regenerating_reproduces_the_asset(scene):
    spec = build_spec(_joint(scene), LOADS0, name=Path(scene).stem)
    fresh = mujoco.MjModel.from_xml_string(scene_xml(spec))
    shipped = mujoco.MjModel.from_xml_path(str(ROOT / "assets" / scene))
    assert_same_arrays(fresh, shipped, ("site_pos", "tendon_user", "numeric_data", "eq_data", "body_pos", "jnt_axis"))


@pytest.mark.versions
def test_write_assets_reproduces_the_shipped_files(tmp_path):
    """assets/ is what mjjoint.scene.assets.write_assets generates (header comment included), by meaning."""
    for path in write_assets(str(tmp_path)):
        assert_same_file(path, ROOT / "assets" / Path(path).name)


def test_scene_path_finds_every_shipped_scene():
    for name in SHIPPED_SCENES:
        assert scene_path(name).read_text() == (ROOT / "assets" / name).read_text()
    with pytest.raises(FileNotFoundError, match=r"c7t1_circle\.xml"):
        scene_path("nope.xml")


def test_home_is_the_section_5_1_equilibrium():
    scene = Scene(str(ROOT / "assets" / "c7t1_circle.xml"))
    scene.reset()
    mujoco.mj_forward(scene.model, scene.data)
    q = scene.data.qfrc_passive + scene.data.qfrc_actuator + scene.load_force(LOADS0)
    jac = scene.data.efc_J.reshape(scene.data.nefc, -1)
    lam = np.linalg.lstsq(jac.T, -q, rcond=None)[0]
    assert np.abs(q + jac.T @ lam).max() < 1e-10
    assert scene.state(jac.T @ lam).F8 / units.LBF_TO_N == pytest.approx(6.859086663975, rel=1e-10)


def _edit(xml: str, old: str, new: str) -> str:
    assert old in xml
    return xml.replace(old, new, 1)


@pytest.mark.parametrize("old, new, match", [
    ('name="load_point"', 'name="lp"', "no site 'load_point'"),
    ('name="mjjoint_alpha"', 'name="alpha"', "no custom numeric 'mjjoint_alpha'"),
    ('<site site="c7_elem3"', '<site site="c7_elem4"', "tendon 'elem3' must run"),
    ('name="facet_gap"', 'name="gap"', "facet_gap"),
])
def test_bad_scenes_are_named(tmp_path, old, new, match):
    xml = (ROOT / "assets" / "c7t1_circle.xml").read_text()
    path = tmp_path / "bad.xml"
    path.write_text(_edit(xml, old, new).replace('tendon="facet_gap"', 'tendon="gap"')
                    if old == 'name="facet_gap"' else _edit(xml, old, new))
    with pytest.raises(SceneError, match=match):
        Scene(str(path))


def test_non_positive_mass_and_bad_constants():
    j = _joint("c7t1_circle.xml")
    with pytest.raises(InputError, match=r"inertial\.mass_kg"):
        build_spec(j, LOADS0, c7_inertial=Inertial(0.0, (1e-4, 1e-4, 1e-4), (0.0, 0.0), "test"))
    bad = copy.deepcopy(j)
    bad["elements"][1]["constants"] = [1.0, 2.0, 3.0]
    with pytest.raises(InputError, match=r"elements\[1\]\.constants"):
        build_spec(bad, LOADS0)


def test_tested_range_travels_through_the_scene(tmp_path):
    """A joint's ``tested_range`` (lb-in-s here) is in the scene, comes back in SI from export, and is the
    limit the reference's range warnings use (so a scene's runs warn as the joint file's would)."""
    j = _joint("c7t1.xml")
    pll = next(i for i, e in enumerate(j["elements"]) if e["name"] == "posterior_longitudinal_ligament")
    j["elements"][pll]["tested_range"] = [-0.01, 0.03]
    path = tmp_path / "tested.xml"
    path.write_text(scene_xml(build_spec(j, LOADS0)))
    exported = export_joint(mujoco.MjModel.from_xml_path(str(path)))
    assert exported["elements"][pll]["tested_range"] == pytest.approx([-0.01 * 0.0254, 0.03 * 0.0254], rel=1e-15)
    assert all("tested_range" not in e for k, e in enumerate(exported["elements"]) if k != pll)
    assert parse_joint(exported).elements[pll].tested_range == pytest.approx((-0.000254, 0.000762), rel=1e-15)
    reference = load_joint(exported)
    assert reference.elements[pll].tested_range == pytest.approx((-0.000254, 0.000762), rel=1e-15)
    history = solve_history(reference, Loads.from_arrays(*RAMP_ROWS.T))
    pll_lines = [w for w in history.warnings if w.split(": ")[1].startswith("posterior_longitudinal_ligament.")]
    assert pll_lines and all("[-0.000254, 0.000762] m" in w for w in pll_lines)


def test_bad_tested_range_is_named():
    j = _joint("c7t1.xml")
    j["elements"][2]["tested_range"] = [0.03, 0.01]
    with pytest.raises(InputError, match=r"elements\[2\]\.tested_range"):
        build_spec(j, LOADS0)


def test_tangent_fit_recentred_is_exact_at_its_centre_and_tracks_atan():
    """The follower's tangent-angle coupling refitted about a contact 5 mm away (recentre_tangent_fits)."""
    import math

    from mjjoint.model.geometry import Polynomial
    from mjjoint.scene.facets import FIT_HALF_RANGE, _angle_fit

    curve, x0 = Polynomial((0.0, 0.0, -23.62204724409449)), -0.002269073482915658
    built, err0 = _angle_fit(curve, x0, 1.0)
    assert built[0] == 0.0 and err0 < 1e-8

    def exact(u):
        return np.arctan([curve.f(x0 + v, 1) for v in np.atleast_1d(u)]) - math.atan(curve.f(x0, 1))

    centre = -5e-3
    u = centre + np.linspace(-FIT_HALF_RANGE, FIT_HALF_RANGE, 201)
    coef, err = _angle_fit(curve, x0, 1.0, centre)
    fitted = np.polynomial.polynomial.polyval(u, coef)
    assert abs(np.polynomial.polynomial.polyval(centre, coef) - exact(centre)[0]) < 1e-13
    assert np.max(np.abs(fitted - exact(u))) < 1e-8 and err < 1e-8
    stale = np.polynomial.polynomial.polyval(u, built)  # the built fit, 5 mm from its range
    assert np.max(np.abs(stale - exact(u))) > 1e-6
