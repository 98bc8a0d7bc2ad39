"""``mjjoint view SCENE``: MuJoCo's interactive viewer on a scene with its tissue forces and a load history, or
``--video OUT.mp4``: the same dynamic run rendered offscreen (no display needed).

The scene runs on its own (:func:`mjjoint.engine.playback.playback_scene`): the engine plugin
``mjjoint.tissue`` adds Eq 2.1's forces and applies the loads, interpolated at the simulation time from
the scene's armed load table, so the viewer's own ``mj_step`` loop is the dynamic run, from rest in the
static equilibrium under the first row. The viewer's reset (Backspace) goes to qpos 0, the keyframe ``home``
(the section 5.1 state), at t = 0, from which the loads drive the joint again.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import sys
from pathlib import Path

from mjjoint import units as unit_conversion
from mjjoint.cli.commands import summary
from mjjoint.cli.options import input_file, notice, timestep
from mjjoint.engine.dynamic import DEFAULT_INTEGRATOR, DEFAULT_TIMESTEP, INTEGRATORS
from mjjoint.engine.playback import frames, playback_scene
from mjjoint.errors import ExitCode, InputError
from mjjoint.model.loads import read_chain_loads, read_loads
from mjjoint.output.files import check_output_file
from mjjoint.output.render import VIDEO_MODULES, magnification, render_video
from mjjoint.scene.export import export_chain
from mjjoint.scene.head_neck import read_head
from mjjoint.scene.load import load_model
from mjjoint.scene.params import chain_levels

#: Video frame rate and the default length of the video [s] (the history is slowed down to fill it).
FPS = 25.0
VIDEO_SECONDS = 4.0


def add_parser(sub) -> None:
    p = sub.add_parser("view", help=summary("view"),
                       description="Open MuJoCo's interactive viewer on SCENE with its tissue forces (the engine "
                                   "plugin mjjoint.tissue) and the load history applied at C7's load point, "
                                   "starting at rest in the static equilibrium under the first row; or, with "
                                   "--video, run the same dynamic history and render it offscreen to an MP4 "
                                   "(no display needed; needs pip install \"mjjoint[video]\").")
    p.add_argument("scene", type=input_file, help="MJCF scene of an mjjoint joint or chain")
    p.add_argument("--loads", type=input_file, help="loads CSV t,F13,F23,M3 (default: the shipped ramp)")
    p.add_argument("--video", type=Path, metavar="OUT.mp4", help="write an MP4 of the dynamic run instead")
    p.add_argument("--seconds", type=float, default=VIDEO_SECONDS,
                   help=f"length of the video [s] (default {VIDEO_SECONDS:g}; the history is slowed down to fill it)")
    p.add_argument("--timestep", type=timestep, default=DEFAULT_TIMESTEP, metavar="S",
                   help=f"MuJoCo time step [s] (default {DEFAULT_TIMESTEP:g})")
    p.add_argument("--integrator", choices=tuple(INTEGRATORS), default=DEFAULT_INTEGRATOR,
                   help=f"MuJoCo integrator (default {DEFAULT_INTEGRATOR})")
    p.set_defaults(func=run)


def _check_display() -> None:
    """The interactive viewer needs a display (GLFW): on Linux, an X11 or Wayland one."""
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise InputError("view", "a display for MuJoCo's interactive viewer (DISPLAY and WAYLAND_DISPLAY are not "
                         "set here); --video OUT.mp4 renders the run offscreen instead")


def _largest_rotation(model, qpos):
    """The vertebra whose hinge (``<name>_rot``) turns most from the first frame of ``qpos`` (frames × nq), and
    that change per frame [deg] (a name and an array)."""
    import mujoco
    import numpy as np

    hinges = [j for j in range(model.njnt) if model.joint(j).name.endswith("_rot")
              and model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE]
    if not hinges:
        return "hinge", np.zeros(len(qpos))
    change = {j: np.degrees(qpos[:, model.jnt_qposadr[j]] - qpos[0, model.jnt_qposadr[j]]) for j in hinges}
    j = max(hinges, key=lambda j: float(np.max(np.abs(change[j]))))
    return model.joint(j).name.removesuffix("_rot"), change[j]


def run(args: argparse.Namespace) -> int:
    if args.video is None:
        _check_display()
    else:
        check_output_file(args.video, "--video")
        if args.video.suffix.lower() != ".mp4":
            raise InputError("--video", "an .mp4 file name", str(args.video))
        if not 0.0 < args.seconds <= 600.0:
            raise InputError("--seconds", "a length in (0, 600] s", args.seconds)
        missing = [name for name in VIDEO_MODULES if importlib.util.find_spec(name) is None]
        if missing:
            raise InputError("--video", f"imageio and imageio-ffmpeg installed (pip install \"mjjoint[video]\"; "
                             f"missing: {', '.join(missing)})", str(args.video))
    model = load_model(args.scene)
    if read_head(model) is not None:
        raise InputError("scene", "a joint or chain scene driven by a load history; a head-neck scene is driven by a "
                         f"crash pulse at T1: run 'mjjoint impact {args.scene} --out DIR' for its history and figures",
                         "a head-neck scene", str(args.scene))
    if chain_levels(model) is None:
        loads, reading = read_loads(args.loads, unit_conversion.SI)
    else:
        loads, reading = read_chain_loads(args.loads, export_chain(model))
    notice(reading)
    scene = playback_scene(args.scene, loads, timestep=args.timestep, integrator=args.integrator)
    if args.video is None:
        import mujoco.viewer

        mujoco.viewer.launch(scene.model, scene.data)
        return ExitCode.OK
    count = max(2, round(args.seconds * FPS))
    times, qpos = frames(scene, loads, count)
    import numpy as np

    name, angle = _largest_rotation(scene.model, qpos)
    magnify = magnification(float(np.max(np.abs(angle)))) if scene.model.nq == scene.model.nv else 1.0
    if render_video(scene.model, qpos, args.video, fps=FPS, times=times, magnify=magnify,
                    readout=(f"{name} rotation [deg]", angle)) is None:
        print("mjjoint: error: no OpenGL backend could render offscreen here (tried MUJOCO_GL=egl, osmesa)",
              file=sys.stderr)
        return ExitCode.INPUT
    span = loads[-1, 0] - loads[0, 0]
    shown = "" if magnify == 1.0 else f", motion magnified x{magnify:g} (peak {name} rotation " \
        f"{float(np.max(np.abs(angle))):.3g} deg; the frames say so)"
    print(f"wrote {args.video}: {count} frames at {FPS:g} fps, t = {loads[0, 0]:g} … {loads[-1, 0]:g} s "
          f"({span / args.seconds:.3g} simulated s per video s){shown}")
    return ExitCode.OK
