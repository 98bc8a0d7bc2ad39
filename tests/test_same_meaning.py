"""The regeneration tests' comparison (tests/same_meaning.py): it lets a last-digit change pass and fails on a
change of meaning, in a shipped scene, in a shipped JSON file and in a compiled model."""

from __future__ import annotations

import json
import re

import mujoco
import numpy as np
import pytest

from mjjoint.resources import scene_path
from tests.same_meaning import assert_same_arrays, assert_same_file, assert_same_json, assert_same_text

SCENE = scene_path("c7t1.xml").read_text()
#: The first number of the shipped scene printed with 15 or more digits (a computed one), and two edits of it.
CONSTANT = re.search(r"-?\d+\.\d{14,}", SCENE).group()
VALUE = float(CONSTANT)
LAST_BIT, REAL_CHANGE = repr(VALUE * (1 + 2.3e-16)), repr(VALUE * (1 + 1e-11))


def test_a_last_digit_passes_a_changed_constant_fails():
    assert LAST_BIT != CONSTANT != REAL_CHANGE
    assert_same_text(SCENE.replace(CONSTANT, LAST_BIT), SCENE)  # a float's last bit: the same meaning
    with pytest.raises(AssertionError, match=f"number {re.escape(REAL_CHANGE)} against {re.escape(CONSTANT)}"):
        assert_same_text(SCENE.replace(CONSTANT, REAL_CHANGE), SCENE)  # 1e-11 relative: a real change


def test_text_between_the_numbers_is_exact():
    with pytest.raises(AssertionError, match="text"):
        assert_same_text(SCENE.replace('name="C7"', 'name="C6"', 1), SCENE)
    with pytest.raises(AssertionError, match="numbers against"):
        assert_same_text(SCENE.replace(CONSTANT, f"{CONSTANT} 0"), SCENE)


def test_json_numbers_at_the_tolerance_strings_and_keys_exact():
    shipped = json.loads(scene_path("c2t1.json").read_text())
    nudged = json.loads(json.dumps(shipped))
    nudged["levels"][0]["elements"][0]["constants"][1] *= 1 + 1e-15
    assert_same_json(nudged, shipped)
    nudged["levels"][0]["elements"][0]["constants"][1] *= 1 + 1e-9
    with pytest.raises(AssertionError, match=r"\.levels\[0\]\.elements\[0\]\.constants\[1\]"):
        assert_same_json(nudged, shipped)
    renamed = json.loads(json.dumps(shipped))
    renamed["levels"][0]["elements"][0]["name"] += " "
    with pytest.raises(AssertionError, match="name"):
        assert_same_json(renamed, shipped)
    with pytest.raises(AssertionError, match="keys"):
        assert_same_json({**shipped, "extra": 1}, shipped)
    with pytest.raises(AssertionError):
        assert_same_json({"flag": True}, {"flag": 1})  # a boolean is not a number


def test_a_file_is_compared_by_its_kind(tmp_path):
    changed = tmp_path / "c7t1.xml"
    changed.write_text(SCENE.replace(CONSTANT, REAL_CHANGE))
    with pytest.raises(AssertionError, match=r"c7t1\.xml"):
        assert_same_file(changed, scene_path("c7t1.xml"))
    (tmp_path / "c2t1.json").write_text(json.dumps(json.loads(scene_path("c2t1.json").read_text()), indent=1))
    assert_same_file(tmp_path / "c2t1.json", scene_path("c2t1.json"))  # other white space, same meaning


def test_compiled_models_compare_their_arrays():
    a = mujoco.MjModel.from_xml_string(SCENE)
    b = mujoco.MjModel.from_xml_string(SCENE)
    assert_same_arrays(a, b, ("tendon_user", "body_pos"))
    b.tendon_user[0, 3] *= 1 + 1e-10
    with pytest.raises(AssertionError, match=r"tendon_user\[\(0, 3\)\]"):
        assert_same_arrays(a, b, ("tendon_user", "body_pos"))
    with pytest.raises(AssertionError, match="shape"):
        assert_same_json(np.zeros(3), np.zeros(4))


def test_a_rounded_file_s_number_may_straddle_its_rounding_by_one_unit_and_no_more():
    """With ``rounded`` a float written to 6 decimals may land one unit of that decimal away (a value a hair from
    the boundary on another numpy); two units, an int, or a number printed in full do not pass."""
    want = {"constants": [56904.647882, 1.5e-06, 0.9876], "specimens": 6}
    assert_same_json({"constants": [56904.647881, 1.6e-06, 0.9877], "specimens": 6}, want, rounded=True)
    for key, value in (("constants", [56904.64788, 1.5e-06, 0.9876]),  # 2 units of the finer printing
                       ("constants", [56904.647884, 1.5e-06, 0.9876]),
                       ("constants", [56904.647882, 1.7e-06, 0.9876]),
                       ("specimens", 7)):
        with pytest.raises(AssertionError):
            assert_same_json({**want, key: value}, want, rounded=True)
    with pytest.raises(AssertionError):  # without it: the straddle is a difference
        assert_same_json({**want, "constants": [56904.647881, 1.5e-06, 0.9876]}, want)
    full = 0.12345678901234566
    with pytest.raises(AssertionError):  # a number printed in full: its unit is 1e-17, RTOL rules
        assert_same_json([full * (1 + 1e-11)], [full], rounded=True)
