"""The scene picture's labels: what they name, and that each lands on its point in the render."""

from __future__ import annotations

import json
import os
import pickle
import subprocess
import sys

import mujoco
import numpy as np
import pytest
from matplotlib.image import imread

from mjjoint.cli.run import scene_labels
from mjjoint.engine.scene import Scene
from mjjoint.output.render import render_scene
from tests.helpers import ASSETS, DEFAULT, no_render_backend


def _home(path) -> Scene:
    sc = Scene(str(path))
    sc.reset()
    mujoco.mj_forward(sc.model, sc.data)
    return sc


def test_labels_name_vertebrae_elements_facet_and_load():
    names = [text for text, _ in scene_labels(_home(DEFAULT))]
    assert names == ["T1", "C7", "3 disc anterior", "4 disc posterior", "5 anterior longitudinal ligament",
                     "6 posterior longitudinal ligament", "7 posterior arch ligaments", "facet contact",
                     "load point (2,2)"]
    assert [text for text, _ in scene_labels(_home(ASSETS / "c2t1.xml"))] == ["T1", "C7", "C6", "C5", "C4", "C3",
                                                                            "C2"]


@pytest.mark.slow
def test_a_label_lands_on_its_point_in_the_render(tmp_path):
    sc = _home(DEFAULT)
    load = next(xyz for text, xyz in scene_labels(sc) if text.startswith("load point"))
    target = tmp_path / "bare.png"
    request = pickle.dumps((sc.model, sc.data, 400, 300, [("load", [float(v) for v in load])]))
    env = {k: v for k, v in os.environ.items() if k != "PYOPENGL_PLATFORM"} | {"MUJOCO_GL": "egl"}
    child = subprocess.run([sys.executable, "-m", "mjjoint.output.render", "picture", str(target)], input=request,
                           env=env, capture_output=True, timeout=120, check=False)
    if child.returncode != 0:
        if render_scene(sc.model, sc.data, tmp_path / "probe.png") is None:
            no_render_backend("the label's place is not checked")
        raise AssertionError(f"the EGL render child failed: {child.stderr.decode(errors='replace')[-2000:]}")
    (_, u, v), = json.loads(target.with_suffix(".json").read_text())["labels"]
    image = imread(target)
    row, col = round(v), round(u)
    patch = image[row - 1:row + 2, col - 1:col + 2, :3]
    r, g, b = patch.reshape(-1, 3).mean(axis=0)
    assert g > 0.3 and g > 1.5 * r and g > 1.5 * b  # the load-point site is drawn green (rgba 0.1 0.7 0.2)
    assert not np.allclose(image[5, 5, :3], patch.reshape(-1, 3).mean(axis=0), atol=0.05)
