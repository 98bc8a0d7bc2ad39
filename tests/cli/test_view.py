"""``mjjoint view SCENE --video OUT.mp4``: the dynamic run rendered offscreen; bad outputs refused before any work."""

from __future__ import annotations

import numpy as np
import pytest

from mjjoint.cli.app import main
from mjjoint.errors import ExitCode
from mjjoint.resources import scene_path
from tests.helpers import no_render_backend

SCENE = str(scene_path("c7t1.xml"))


@pytest.mark.slow
def test_video_of_the_dynamic_run(tmp_path, capsys):
    imageio = pytest.importorskip("imageio.v2")
    pytest.importorskip("imageio_ffmpeg")
    out = tmp_path / "ramp.mp4"
    code = main(["view", SCENE, "--video", str(out), "--seconds", "0.4"])
    captured = capsys.readouterr()
    err = captured.err
    if code == ExitCode.INPUT and "no OpenGL backend" in err:
        no_render_backend("nothing to check")
    assert code == ExitCode.OK, err
    assert "motion magnified x10 (peak C7 rotation 0.758 deg" in captured.out  # the ramp's 0.76 deg, made visible
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ramp.mp4"]  # no partial file left
    with imageio.get_reader(out) as reader:
        assert reader.get_meta_data()["fps"] == 25.0
        video = np.stack([frame for frame in reader.iter_data()])
    assert video.shape == (10, 480, 640, 3)
    assert np.abs(video[-1].astype(int) - video[0].astype(int)).max() > 50  # C7 moved under the ramp


@pytest.mark.parametrize("target, field", [("nowhere/out.mp4", "--video"), ("out.gif", "--video")])
def test_bad_video_target_is_refused_before_any_work(tmp_path, capsys, target, field):
    code = main(["view", str(tmp_path / "missing.xml"), "--video", str(tmp_path / target)])
    assert code == ExitCode.INPUT
    assert field in capsys.readouterr().err  # the output, not the (missing) scene, is named: checked first
    assert list(tmp_path.iterdir()) == []


def test_the_viewer_gets_a_scene_that_runs_its_history(monkeypatch):
    """No display here: the viewer is replaced by a recorder; what it is given must move under the loads on its own
    (its own loop only calls mj_step)."""
    import mujoco
    import mujoco.viewer

    from mjjoint.native import has_plugin

    shown = []
    monkeypatch.setenv("DISPLAY", ":0")
    monkeypatch.setattr(mujoco.viewer, "launch", lambda model, data: shown.append((model, data)))
    assert main(["view", SCENE, "--timestep", "1e-5", "--integrator", "Euler"]) == ExitCode.OK
    (model, data), = shown
    assert has_plugin(model) and mujoco.get_mjcb_passive() is None
    assert np.all(data.qvel == 0.0)  # at rest in the static equilibrium under row 0
    rot = model.joint("C7_rot").qposadr[0]
    start = data.qpos[rot]
    for _ in range(2000):  # 20 ms of the ramp
        mujoco.mj_step(model, data)
    assert data.qpos[rot] - start > 1e-3  # flexed by the ramp's moment: 1.49e-3 rad at 20 ms


def test_no_display_is_a_clear_error_before_any_work(monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr("sys.platform", "linux")
    assert main(["view", "missing.xml"]) == ExitCode.INPUT
    assert "--video OUT.mp4 renders the run offscreen" in capsys.readouterr().err


def test_a_small_motion_is_magnified_to_be_seen():
    from mjjoint.output.render import VISIBLE_ROTATION_DEG, magnification

    assert magnification(0.758) == 10.0  # the shipped ramp's C7 rotation: 7.6 deg on screen
    assert magnification(0.03) == 200.0
    assert magnification(VISIBLE_ROTATION_DEG) == 1.0 and magnification(40.0) == 1.0 and magnification(0.0) == 1.0
    for peak in (0.758, 0.03, 2.4, 4.99):
        assert magnification(peak) * peak >= VISIBLE_ROTATION_DEG


def test_each_frame_carries_its_time_and_a_scale_bar():
    """The stamp writes white text top left and a white bar bottom left of its scale's length."""
    from mjjoint.output.render import _stamp

    black = np.zeros((480, 640, 3), dtype=np.uint8)
    first = _stamp(black, ["t = 0.0000 s", "motion magnified x10"], 150.0, 20.0)
    later = _stamp(black, ["t = 0.1000 s", "motion magnified x10"], 150.0, 20.0)
    assert first[:60, :250].max() == 255 and not np.array_equal(first[:40], later[:40])  # the time changes
    row = round(0.94 * 480)
    bar = np.flatnonzero(first[row, :, 0] > 200)
    assert abs((bar[-1] - bar[0]) - 150) <= 2  # the scale bar's length in pixels


@pytest.mark.parametrize("video", [True, False], ids=["video", "viewer"])
def test_a_head_neck_scene_is_refused_with_its_reason(tmp_path, capsys, monkeypatch, video):
    monkeypatch.setenv("DISPLAY", ":0")  # the refusal comes before the viewer would need one
    argv = ["view", str(scene_path("head_neck.xml"))] + (["--video", str(tmp_path / "hn.mp4"), "--seconds", "2"]
                                                         if video else [])
    assert main(argv) == ExitCode.INPUT
    err = capsys.readouterr().err
    assert "Traceback" not in err and "head" in err and "mjjoint impact" in err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_the_loads_notice_is_a_sentence_not_a_repr(tmp_path, capsys):
    pytest.importorskip("imageio_ffmpeg")
    loads = tmp_path / "ramp.csv"
    loads.write_text("# units: lb-in-s\nt,F13,F23,M3\n0,0,-12,8\n0.002,0,-12,8.1\n")
    main(["view", SCENE, "--loads", str(loads), "--video", str(tmp_path / "r.mp4"), "--seconds", "0.08"])
    err = capsys.readouterr().err
    assert "Reading(" not in err and "lb-in-s" in err
