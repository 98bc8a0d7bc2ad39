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


def test_labels_name_every_part_in_anatomical_words():
    names = [text for text, _ in scene_labels(_home(DEFAULT))]
    assert names == ["T1 vertebral body (fixed)", "C7 vertebral body", "intervertebral disc, anterior",
                     "intervertebral disc, posterior", "anterior longitudinal ligament",
                     "posterior longitudinal ligament",
                     "posterior arch ligaments (flavum, interspinous, supraspinous)",
                     "facet joint C7-T1: contact point",
                     "facet circle centres (their distance holds the contact)",
                     "load point on C7: the applied forces act here"]
    assert not any("(2,2)" in name or name[0].isdigit() for name in names)  # no paper notation
    chain = [text for text, _ in scene_labels(_home(ASSETS / "c2t1.xml"))]
    assert chain[:7] == [f"{v} vertebral body" + (" (fixed)" if v == "T1" else "")
                         for v in ("T1", "C7", "C6", "C5", "C4", "C3", "C2")]
    assert chain[7:] == [*names[2:7], "facet joint C2-C3: contact point", names[8],
                         "load point on C2: the applied forces act here"]


def test_the_labels_sit_beside_the_render(tmp_path):
    """Labels go into margins beside the render (not over the bones); without labels the picture is the render's
    width."""
    from mjjoint.output.render import LABEL_MARGIN_PX, _png, compose

    bare = tmp_path / "bare.png"
    bare.write_bytes(_png(np.zeros((120, 200, 3), dtype=np.uint8)))
    out = compose(bare, tmp_path / "labelled.png", "c7t1", 101.0,
                  labels=[("a long label that wraps onto a second line at forty characters", 20.0, 30.0),
                          ("right", 180.0, 31.0)])
    shown = imread(out)
    assert shown.shape[1] == 200 + 2 * LABEL_MARGIN_PX
    render = shown[60:140, LABEL_MARGIN_PX + 2:LABEL_MARGIN_PX + 198, :3]  # below the title, above the scale bar
    assert render.max() < 0.9  # nothing white (no text) drawn over the black render, the leader lines grey
    assert shown[:, :LABEL_MARGIN_PX - 10, :3].min() < 0.3  # dark text in the left margin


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
