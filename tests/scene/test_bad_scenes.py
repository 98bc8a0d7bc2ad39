"""Bad scenes give a :class:`~mjjoint.scene.params.SceneError` that names what is wrong.

Each case edits a copy of ``assets/c7t1.xml`` as text and checks that
:class:`mjjoint.engine.scene.Scene` refuses it with the project's error type (never an
exception from inside MuJoCo, a ``KeyError`` or a silent NaN) and that the message
names the offending item.
"""

import re

import mujoco
import numpy as np
import pytest

from mjjoint.engine.scene import Scene
from mjjoint.errors import MjjointError
from mjjoint.scene.params import SceneError
from tests.helpers import ROOT

XML = (ROOT / "assets" / "c7t1.xml").read_text()


def _sub(pattern: str, new: str, xml: str = XML, count: int = 1) -> str:
    """``re.sub`` that insists the pattern occurs (so a stale edit cannot pass silently)."""
    out, n = re.subn(pattern, new, xml, count=count, flags=re.S)
    assert n >= 1, f"pattern {pattern!r} not in the scene"
    return out


def _drop_tendon(xml: str, name: str) -> str:
    xml = _sub(rf'\s*<spatial name="{name}".*?</spatial>', "", xml)
    return _sub(rf'\s*<general name="A1_{name}"[^>]*/>', "", xml)


CASES = {
    "missing load site": (_sub('name="load_point"', 'name="lp"'), "no site 'load_point'"),
    "missing facet origin site": (_sub('name="t1_facet"', 'name="t1_f"'), "no site 't1_facet'"),
    "element site renamed": (_sub('name="c7_elem3"', 'name="c7_x3"', _sub('site="c7_elem3"', 'site="c7_x3"')),
                             "tendon 'elem3' must run from site 't1_elem3' to site 'c7_elem3'"),
    "missing element tendon": (_drop_tendon(XML, "elem5"), "no element tendon 'elem5'"),
    "missing A1 actuator": (_sub(r'\s*<general name="A1_elem4"[^>]*/>', ""), "no actuator 'A1_elem4'"),
    "missing facet tendon": (_sub(r'<spatial name="facet_gap"', '<spatial name="gap"'),
                             "no tendon 'facet_gap'"),
    "missing numeric alpha": (_sub('name="mjjoint_alpha"', 'name="alpha"'), "no custom numeric 'mjjoint_alpha'"),
    "missing numeric loads0": (_sub('name="mjjoint_loads0"', 'name="loads0"'),
                               "no custom numeric 'mjjoint_loads0'"),
    "missing numeric options": (_sub('name="mjjoint_options"', 'name="opts"'),
                                "no custom numeric 'mjjoint_options'"),
    "missing numeric facet curve": (_sub('name="mjjoint_c7_facet"', 'name="c7f"'),
                                    "no custom numeric 'mjjoint_c7_facet'"),
    "missing text element name": (_sub(r'\s*<text name="mjjoint_elem6"[^>]*/>', ""),
                                  "no custom text 'mjjoint_elem6'"),
    "loads0 of the wrong length": (_sub(r'name="mjjoint_loads0" size="3" data="([^ ]+) ([^ ]+) [^"]+"',
                                        r'name="mjjoint_loads0" size="2" data="\1 \2"'),
                                   "'mjjoint_loads0' must hold 3 numbers"),
    "initial of the wrong length": (_sub(r'name="mjjoint_initial" size="3" data="([^ ]+) ([^ ]+) [^"]+"',
                                         r'name="mjjoint_initial" size="2" data="\1 \2"'),
                                    "'mjjoint_initial' must hold 3 numbers"),
    "tendon constants too short": (_sub(r'(<spatial name="elem3"[^>]*user="[^"]*) [^ "]+"', r'\1"'),
                                   "tendon 'elem3': user data must hold the 19 numbers"),
    "tendon constants too long": (_sub(r'(<spatial name="elem3"[^>]*user="[^"]*)"', r'\1 1"'),
                                  "MuJoCo cannot load"),
    "facet curve malformed": (_sub(r'name="mjjoint_t1_facet" size="4" data="0',
                                   'name="mjjoint_t1_facet" size="4" data="7'),
                              "mjjoint_t1_facet"),
    "missing facet coupling": (_sub(r'<joint name="facet_t1" joint1', '<joint name="t1" joint1'),
                               "no equality 'facet_t1'"),
    "NaN in a numeric": (_sub(r'name="mjjoint_alpha" size="1" data="[^"]+"',
                              'name="mjjoint_alpha" size="1" data="nan"'),
                         "'mjjoint_alpha' holds a non-finite number"),
    "NaN in the law constants": (_sub(r'(<spatial name="elem4"[^>]*user="[^ ]+ [^ ]+ )[^ ]+', r'\1nan'),
                                 "tendon 'elem4': user data holds a non-finite number"),
    "zero C7 mass": (_sub(r'mass="0\.2132325"', 'mass="0"'), "mass and inertia of moving bodies must be larger than "
                     "mjMINVAL\nElement name 'C7'"),
    "negative C7 mass": (_sub(r'mass="0\.2132325"', 'mass="-0.2132325"'), "mass and inertia of moving bodies "
                         "must be larger than mjMINVAL\nElement name 'C7'"),
    "missing facet weld": (_sub(r'<weld name="facet_weld"', '<weld name="weld"'),
                           "no equality 'facet_weld' (the facet constraint"),
    "missing hinge": (_sub(r'name="C7_rot"', 'name="C7_r"'), "no joint 'C7_rot'"),
    "missing home keyframe": (_sub(r'<key name="home"', '<key name="start"'), "no keyframe 'home'"),
    "not MJCF": ("<mujoco><worldbody><bogus/></worldbody></mujoco>", "MuJoCo cannot load"),
    "truncated file": (XML[: len(XML) // 2], "MuJoCo cannot load"),
    "plain MuJoCo model": ("<mujoco><worldbody><body><joint/><geom size='.1'/></body></worldbody></mujoco>",
                           "no custom numeric 'mjjoint_options'"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_scene_is_named(tmp_path, monkeypatch, case):
    monkeypatch.chdir(tmp_path)  # MuJoCo writes MUJOCO_LOG.TXT (NaN warnings) into the working directory
    xml, match = CASES[case]
    path = tmp_path / "bad.xml"
    path.write_text(xml)
    with pytest.raises(SceneError, match=re.escape(match)) as info:
        Scene(str(path))
    assert isinstance(info.value, MjjointError)
    assert "bad.xml" in str(info.value) or case not in ("not MJCF", "truncated file")


def test_missing_file_is_named(tmp_path):
    with pytest.raises(SceneError, match="MuJoCo cannot load"):
        Scene(str(tmp_path / "nowhere.xml"))


@pytest.mark.parametrize("field, value, match", [
    ("body_mass", 0.0, "body 'C7' must have a positive mass"),
    ("body_mass", -1.0, "body 'C7' must have a positive mass"),
    ("body_mass", np.nan, "body 'C7' must have a positive mass"),
    ("body_inertia", 0.0, "body 'C7' must have a positive inertia"),
])
def test_compiled_model_with_bad_mass_is_named(field, value, match):
    """A compiled model edited in memory (no MuJoCo compiler to catch it)."""
    m = mujoco.MjModel.from_xml_string(XML)
    getattr(m, field)[m.body("C7").id] = value
    with pytest.raises(SceneError, match=re.escape(match)):
        Scene(m)


def test_the_unedited_scene_loads():
    """The control: the edits above, not the scene, are what is rejected."""
    Scene(str(ROOT / "assets" / "c7t1.xml"))


def test_circle_scene_without_its_facet_equality_is_named(tmp_path):
    xml = (ROOT / "assets" / "c7t1_circle.xml").read_text()
    path = tmp_path / "bad_circle.xml"
    path.write_text(_sub(r'<tendon name="facet" ', '<tendon name="gap_eq" ', xml))
    with pytest.raises(SceneError, match=re.escape("no equality 'facet' (the facet constraint of the circular")):
        Scene(str(path))


def test_a_scene_whose_law_block_is_of_another_layout_is_refused_by_the_plugin(tmp_path):
    """A law scene built before the law block grew (one number short of it: no toe slope) would read as Eq 2.1 with
    zero constants; MuJoCo's compile fails instead, the plugin naming the sizes and the remedy."""
    xml = (ROOT / "assets" / "head_neck_physio.xml").read_text(encoding="utf-8")
    assert 'nuser_tendon="31"' in xml
    short = re.sub(r'user="([^"]*) \S+ (\S+)"', r'user="\1 \2"', xml.replace('nuser_tendon="31"', 'nuser_tendon="30"'))
    path = tmp_path / "old_layout.xml"
    path.write_text(short, encoding="utf-8")
    said = "at least 31 (with the law block; 30 here: a scene of another mjjoint version is rebuilt from its JSON)"
    with pytest.raises(ValueError, match=re.escape(said)):
        mujoco.MjModel.from_xml_path(str(path))
