"""What the engine's facet follower moves, as the dynamic reference is given it (mjjoint/check/compare.py,
docs/MODEL.md §17.2)."""

from __future__ import annotations

import pytest

from mjjoint.check.compare import follower_inertia
from mjjoint.engine.scene import Scene
from mjjoint.scene.facets import FOLLOWER_ARMATURE, FOLLOWER_FRACTION, GAP_CLOSED_ARMATURE
from tests.helpers import ASSETS


def test_the_follower_is_read_from_the_compiled_scene():
    scene = Scene(str(ASSETS / "c7t1.xml"))
    (follower,) = follower_inertia(scene)
    m = scene.model
    mass, inertia = float(m.body_mass[scene.levels[0].body]), float(m.body_inertia[scene.levels[0].body][1])
    assert follower["mass"] == pytest.approx(FOLLOWER_FRACTION * mass, rel=1e-12)
    assert follower["inertia"] == pytest.approx(FOLLOWER_FRACTION * inertia, rel=1e-12)
    # the shipped MJCF writes the armatures to six digits; the reference is given the compiled values
    assert follower["slide_armature"] == pytest.approx(FOLLOWER_ARMATURE * mass, rel=1e-5)
    assert follower["hinge_armature"] == pytest.approx(FOLLOWER_ARMATURE * inertia, rel=1e-5)


def test_no_follower_on_circles():
    assert follower_inertia(Scene(str(ASSETS / "c7t1_circle.xml"))) is None


def test_the_gap_slide_carries_its_armature_of_each_mode():
    """Held closed (equality mode) the gap slide h carries GAP_CLOSED_ARMATURE slides' armature; in contact mode,
    where it moves while the facets are apart, one slide's, and the reference is given it (MODEL.md §17.2)."""
    (closed,) = follower_inertia(Scene(str(ASSETS / "c7t1.xml")))
    (contact,) = follower_inertia(Scene(str(ASSETS / "c7t1.xml"), facet="contact"))
    assert closed["gap_armature"] == pytest.approx(GAP_CLOSED_ARMATURE * closed["slide_armature"], rel=1e-12)
    assert contact["gap_armature"] == pytest.approx(contact["slide_armature"], rel=1e-12)


def test_every_level_of_a_chain_has_its_follower():
    assert len(follower_inertia(Scene(str(ASSETS / "c2t1.xml")))) == 6
