"""Offscreen pictures of a scene, framed on its bodies in the sagittal plane.

MuJoCo picks its OpenGL backend once, when ``mujoco`` is first imported, from the
``MUJOCO_GL`` environment variable (``mujoco/rendering/classic/gl_context.py``), and
PyOpenGL picks its platform once per process as well. A process that has already
imported mujoco can therefore not switch to a headless backend. :func:`render_scene`
renders in a child process instead, started with ``MUJOCO_GL`` set: the caller's value
if it has one, else ``egl`` and then ``osmesa``. A child that crashes inside a GL
driver costs only that attempt.

Camera: a free camera on the centre of the scene's geoms, looking along +Y (MuJoCo
X = −x2, anterior, to the right; Z = y2, superior, up), at a distance that fits every
geom and site (so every element's end) into the frame.

Videos (:func:`render_video`): the same camera, framed on the first frame, for a sequence of positions,
encoded as H.264 MP4 by imageio's ffmpeg plugin (the optional extra ``video``: imageio and
imageio-ffmpeg, which brings its own ffmpeg) in the same kind of child process; each frame carries its simulated time,
a scale bar and, where a motion too small to see is magnified (:func:`magnification`), the factor.

Caption: where matplotlib is installed, the rendered image is composed into a figure
with a title (the scene's name and "sagittal view, anterior to the right, superior
up"), a scale bar and the picture's width in mm, both at the camera's focal plane
through the centre of the scene (the view is a perspective one, so nearer and farther
parts are slightly larger and smaller), and the labels the caller names (points projected
through the render's own camera, written in margins beside the render); without matplotlib the bare render is
written.
"""

from __future__ import annotations

import importlib.util
import json
import math
import os
import pickle
import shutil
import struct
import subprocess
import sys
import tempfile
import textwrap
import zlib
from collections.abc import Sequence
from pathlib import Path

import mujoco
import numpy as np

__all__ = ["VIDEO_MODULES", "compose", "magnification", "render_scene", "render_video"]

#: Backends tried, in order, when ``MUJOCO_GL`` is not set.
BACKENDS = ("egl", "osmesa")
#: Seconds allowed to one child (start-up, GL context, one frame).
CHILD_TIMEOUT_S = 120
#: Free space left around the geoms, as a fraction of the framed extent.
MARGIN = 0.15
#: Resolution of the captioned figure [pixels per inch].
CAPTION_DPI = 100
#: Modules :func:`render_video` needs (``pip install "mjjoint[video]"``).
VIDEO_MODULES = ("imageio", "imageio_ffmpeg")
#: Seconds allowed to a video's child per frame (on top of :data:`CHILD_TIMEOUT_S`).
FRAME_TIMEOUT_S = 2.0


def _model_name(model: mujoco.MjModel) -> str:
    """The model's name (the first entry of MuJoCo's names buffer)."""
    return bytes(model.names).split(b"\0", 1)[0].decode("utf-8", "replace")


def render_scene(model: mujoco.MjModel, data: mujoco.MjData, path, *, width: int = 800,
                 height: int = 600, title: str | None = None,
                 labels: Sequence[tuple[str, Sequence[float]]] = (), note: str | None = None) -> Path | None:
    """Write a PNG picture of ``model`` in the state ``data`` (no display needed), captioned.

    Parameters
    ----------
    model, data : mujoco.MjModel, mujoco.MjData
        The scene and its current state (only positions matter; neither is changed).
    path : str or Path
        The PNG to write.
    width, height : int
        Size of the render in pixels; the offscreen buffer of a copy of the model is
        enlarged to fit. The captioned figure adds its title and caption above and below.
    title : str, optional
        The scene's name in the title (default: the model's name).
    labels : sequence of (text, (x, y, z)), optional
        Names of points of the scene (MuJoCo world coordinates), drawn with a leader line to each point
        (with matplotlib; projected through the render's own camera), in margins beside the render.
    note : str, optional
        A line under the picture.

    Returns
    -------
    Path or None
        ``path``, or None when no OpenGL backend could render here (then nothing is
        written; the caller says so).
    """
    path = Path(path)
    request = pickle.dumps((model, data, int(width), int(height),
                            [(str(text), [float(v) for v in xyz]) for text, xyz in labels]))
    with tempfile.TemporaryDirectory() as tmp:
        target = Path(tmp) / "scene.png"
        if not _render_child("picture", request, target, CHILD_TIMEOUT_S):
            return None
        path.parent.mkdir(parents=True, exist_ok=True)
        if importlib.util.find_spec("matplotlib") is None:
            path.write_bytes(target.read_bytes())
        else:
            view = json.loads(target.with_suffix(".json").read_text(encoding="utf-8"))
            compose(target, path, title or _model_name(model), 1e3 * view["width_m"], labels=view["labels"],
                    note=note)
        return path


def _render_child(mode: str, request: bytes, target: Path, timeout: float) -> bool:
    """Run ``python -m mjjoint.output.render MODE TARGET`` with ``request`` on stdin under each backend in turn;
    whether one wrote ``target``."""
    chosen = os.environ.get("MUJOCO_GL", "").strip()
    for backend in (chosen,) if chosen else BACKENDS:
        env = {k: v for k, v in os.environ.items() if k != "PYOPENGL_PLATFORM"} | {"MUJOCO_GL": backend}
        try:
            child = subprocess.run([sys.executable, "-m", "mjjoint.output.render", mode, str(target)], input=request,
                                   env=env, capture_output=True, timeout=timeout, check=False)
        except (OSError, subprocess.TimeoutExpired):
            continue
        if child.returncode == 0 and target.is_file():
            return True
    return False


def render_video(model: mujoco.MjModel, qpos: np.ndarray, path, *, fps: float = 25.0, width: int = 640,
                 height: int = 480, times: np.ndarray | None = None, magnify: float = 1.0,
                 readout: tuple[str, np.ndarray] | None = None) -> Path | None:
    """Write an MP4 video of ``model`` through the positions ``qpos`` (no display needed), each frame stamped with
    its simulated time, a scale bar and, where the motion is magnified, by how much.

    Parameters
    ----------
    model : mujoco.MjModel
        The scene (not changed).
    qpos : ndarray, shape (nframe, nq)
        Positions of each frame.
    path : str or Path
        The MP4 to write (written completely or not at all).
    fps : float
        Frames per second of the video.
    width, height : int
        Frame size in pixels (even numbers, for H.264).
    times : ndarray, shape (nframe,), optional
        The simulated time of each frame [s], stamped on it.
    magnify : float
        Each frame shows ``qpos[0] + magnify * (qpos - qpos[0])`` (the motion from the first frame magnified, for
        motions too small to see; :func:`magnification`); the frame says so where it is not 1.
    readout : (str, ndarray), optional
        A quantity's name (with its unit) and its true (not magnified) value per frame, stamped on each.

    Returns
    -------
    Path or None
        ``path``, or None when no OpenGL backend could render here (nothing is written).

    Raises
    ------
    ModuleNotFoundError
        If imageio or imageio-ffmpeg is not installed (:data:`VIDEO_MODULES`).
    """
    missing = [name for name in VIDEO_MODULES if importlib.util.find_spec(name) is None]
    if missing:
        raise ModuleNotFoundError(f"writing a video needs {' and '.join(missing)}: pip install \"mjjoint[video]\"")
    path = Path(path)
    qpos = np.asarray(qpos, dtype=float)
    shown = qpos[0] + float(magnify) * (qpos - qpos[0])
    captions = []
    for k in range(len(qpos)):
        lines = [] if times is None else [f"t = {float(times[k]):.4f} s"]
        if readout is not None:
            lines.append(f"{readout[0]}: {float(readout[1][k]):+.3f} (true)")
        if magnify != 1.0:
            lines.append(f"motion magnified x{magnify:g}")
        captions.append(lines)
    request = pickle.dumps((model, shown, int(width), int(height), float(fps), captions))
    with tempfile.TemporaryDirectory() as tmp:
        target = Path(tmp) / "video.mp4"
        if not _render_child("video", request, target, CHILD_TIMEOUT_S + FRAME_TIMEOUT_S * len(qpos)):
            return None
        path.parent.mkdir(parents=True, exist_ok=True)
        partial = path.with_name(f".{path.name}.partial")
        shutil.copyfile(target, partial)
        os.replace(partial, path)
    return path


VISIBLE_ROTATION_DEG = 5.0
"""A video whose largest rotation from its first frame is below this is magnified (:func:`magnification`)."""


def magnification(peak_deg: float) -> float:
    """The factor (1, 2 or 5 × 10^k, at least 1) that brings a video's largest rotation ``peak_deg`` [deg] from its
    first frame to at least :data:`VISIBLE_ROTATION_DEG`: 1 for a motion already that large (or none)."""
    if not peak_deg > 0.0 or peak_deg >= VISIBLE_ROTATION_DEG:
        return 1.0
    need = VISIBLE_ROTATION_DEG / peak_deg
    power = 10.0 ** math.floor(math.log10(need))
    return next(m * power for m in (1.0, 2.0, 5.0, 10.0) if m * power >= need)


def _scale_bar(width_mm: float) -> float:
    """A round length (1, 2 or 5 × 10^k mm) near a fifth of ``width_mm``."""
    target = width_mm / 5.0
    power = 10.0 ** math.floor(math.log10(target))
    return min((m * power for m in (1.0, 2.0, 5.0, 10.0)), key=lambda v: abs(math.log(v / target)))


LABEL_MARGIN_PX = 260
"""Width of each side margin that holds the labels of a captioned picture [pixels] (none without labels)."""

LABEL_WRAP = 40
"""Characters per line of a label."""


def compose(render: str | Path, path: str | Path, name: str, width_mm: float, *,
            labels: Sequence[tuple[str, float, float]] = (), note: str | None = None) -> Path:
    """Write ``render`` (a PNG) into a figure with a title, a scale bar, its width in mm and labels.

    Parameters
    ----------
    render : str or Path
        The bare rendered PNG.
    path : str or Path
        The captioned PNG to write.
    name : str
        The scene's name, for the title.
    width_mm : float
        The picture's width at the camera's focal plane [mm].
    labels : sequence of (text, u, v)
        Texts and the pixel (column, row) of the render each names: drawn in a margin beside the render (the
        side of the point), spread so that they do not overlap, with a leader line to the point.
    note : str, optional
        A line under the picture (e.g. which level the element labels name).

    Returns
    -------
    Path
    """
    from matplotlib.figure import Figure
    from matplotlib.image import imread

    image = imread(str(render))
    h, w = image.shape[:2]
    margin = LABEL_MARGIN_PX if labels else 0
    top, bottom = 0.55, 0.45 + (0.2 if note else 0.0)  # inches for the title and the caption
    fig = Figure(figsize=((w + 2 * margin) / CAPTION_DPI, h / CAPTION_DPI + top + bottom), dpi=CAPTION_DPI)
    ax = fig.add_axes((0.0, bottom / fig.get_figheight(), 1.0, h / CAPTION_DPI / fig.get_figheight()))
    ax.imshow(image, interpolation="nearest", extent=(0, w, h, 0))
    ax.set_xlim(-margin, w + margin)
    ax.set_ylim(h, 0)
    ax.set_axis_off()
    fig.suptitle(f"{name}: sagittal view, anterior to the right, superior up", y=1.0 - 0.12 / fig.get_figheight(),
                 va="top", fontsize=11)
    bar = _scale_bar(width_mm)
    px = bar / width_mm * w
    x0, y0 = 0.04 * w, 0.94 * h
    ax.plot([x0, x0 + px], [y0, y0], color="white", linewidth=3, solid_capstyle="butt")
    ax.text(x0 + px / 2, y0 - 0.015 * h, f"{bar:g} mm", color="white", ha="center", va="bottom", fontsize=9)
    _draw_labels(ax, labels, w, h)
    caption = (f"picture width {width_mm:.3g} mm, scale bar {bar:g} mm, both at the focal plane through the "
               "scene's centre (perspective view)")
    fig.text(0.5, 0.12 / fig.get_figheight(), caption + (f"\n{note}" if note else ""), ha="center", va="bottom",
             fontsize=8, color="0.25")
    path = Path(path)
    fig.savefig(path)
    return path


def _draw_labels(ax, labels: Sequence[tuple[str, float, float]], w: int, h: int) -> None:
    """Each label in the margin on the side of its point (dark on the white margin, wrapped to
    :data:`LABEL_WRAP`), next to the render, spread so that no two overlap, with a leader line to its point."""
    line = 0.032 * h  # one text line at 8 pt
    for side, x_text, align in (("left", -6.0, "right"), ("right", w + 6.0, "left")):
        own = sorted((v, u, textwrap.fill(text, LABEL_WRAP)) for text, u, v in labels
                     if (u < w / 2) == (side == "left"))
        heights = [line * (text.count("\n") + 1) + 0.4 * line for _, _, text in own]
        rows: list[float] = []
        for (v, _, _), height, before in zip(own, heights, [0.0, *heights][:len(heights)], strict=True):
            low = rows[-1] + 0.5 * (before + height) if rows else 0.5 * height
            rows.append(max(v, low))
        shift = max(0.0, rows[-1] + 0.5 * heights[-1] - h) if rows else 0.0
        rows = [r - shift for r in rows]
        for (v, u, text), row in zip(own, rows, strict=True):
            ax.annotate(text, xy=(u, v), xytext=(x_text, row), ha=align, va="center", fontsize=8, color="0.1",
                        annotation_clip=False,
                        arrowprops={"arrowstyle": "-", "color": "0.55", "linewidth": 0.7, "shrinkA": 2,
                                    "shrinkB": 0})


def _project(model: mujoco.MjModel, camera: mujoco.MjvCamera, point: np.ndarray, width: int,
             height: int) -> tuple[float, float]:
    """Pixel (column, row) of world ``point`` in the render of the free ``camera`` (azimuth 90°, elevation 0:
    looking along +Y, X to the right, Z up)."""
    forward = np.array([0.0, 1.0, 0.0])
    eye = np.asarray(camera.lookat) - camera.distance * forward
    rel = np.asarray(point, dtype=float) - eye
    depth = float(rel @ forward)
    f = 0.5 * height / math.tan(math.radians(model.vis.global_.fovy) / 2.0)
    return 0.5 * width + f * rel[0] / depth, 0.5 * height - f * rel[2] / depth


def _camera(model: mujoco.MjModel, data: mujoco.MjData, aspect: float) -> mujoco.MjvCamera:
    """A free camera looking along +Y that frames every geom and site of the scene."""
    points = np.vstack([data.geom_xpos - model.geom_rbound[:, None], data.geom_xpos + model.geom_rbound[:, None],
                        data.site_xpos])
    lo, hi = points.min(axis=0), points.max(axis=0)
    half = 0.5 * (hi - lo) * (1.0 + MARGIN)
    tan_half_fovy = math.tan(math.radians(model.vis.global_.fovy) / 2.0)
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = 0.5 * (lo + hi)
    cam.distance = half[1] + max(half[2], half[0] / aspect) / tan_half_fovy
    cam.azimuth, cam.elevation = 90.0, 0.0
    return cam


def _png(image: np.ndarray) -> bytes:
    """PNG bytes of an (h, w, 3) uint8 RGB image (no imaging library needed)."""
    h, w, _ = image.shape
    raw = b"".join(b"\x00" + image[row].tobytes() for row in range(h))

    def chunk(kind: bytes, body: bytes) -> bytes:
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))

    header = struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(raw, 6)) \
        + chunk(b"IEND", b"")


def _stamp(image: np.ndarray, lines: Sequence[str], bar_px: float, bar_mm: float) -> np.ndarray:
    """``image`` (h, w, 3 uint8) with ``lines`` written at its top left and a scale bar of ``bar_px`` pixels
    (``bar_mm``) at its bottom left, white (Pillow, which imageio brings)."""
    from PIL import Image, ImageDraw, ImageFont

    h, w = image.shape[:2]
    picture = Image.fromarray(image)
    draw = ImageDraw.Draw(picture)
    font = ImageFont.load_default(size=max(12, h // 32))
    for k, line in enumerate(lines):
        draw.text((0.03 * w, 0.03 * h + k * 1.4 * font.size), line, fill=(255, 255, 255), font=font)
    x0, y0 = 0.04 * w, 0.94 * h
    draw.line([(x0, y0), (x0 + bar_px, y0)], fill=(255, 255, 255), width=3)
    draw.text((x0 + bar_px / 2, y0 - 4), f"{bar_mm:g} mm", fill=(255, 255, 255), font=font, anchor="mb")
    return np.asarray(picture)


def _video_child(target: str) -> None:
    """Render the pickled ``(model, qpos, width, height, fps, captions)`` on stdin into the MP4 ``target``, each
    frame stamped with its caption lines and a scale bar at the focal plane through the scene's centre."""
    import imageio.v2 as imageio

    model, qpos, width, height, fps, captions = pickle.loads(sys.stdin.buffer.read())
    model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
    model.vis.global_.offheight = max(model.vis.global_.offheight, height)
    data = mujoco.MjData(model)
    data.qpos[:] = qpos[0]
    mujoco.mj_forward(model, data)
    camera = _camera(model, data, width / height)
    width_mm = 2e3 * camera.distance * math.tan(math.radians(model.vis.global_.fovy) / 2.0) * width / height
    bar = _scale_bar(width_mm)
    with mujoco.Renderer(model, height=height, width=width) as renderer, \
            imageio.get_writer(target, format="FFMPEG", fps=fps, codec="libx264", macro_block_size=16) as writer:
        for q, lines in zip(qpos, captions, strict=True):
            data.qpos[:] = q
            mujoco.mj_forward(model, data)  # positions, tendon paths
            renderer.update_scene(data, camera=camera)
            writer.append_data(_stamp(renderer.render(), lines, bar / width_mm * width, bar))


def _child(target: str) -> None:
    """Render the pickled ``(model, data, width, height, labels)`` on stdin into ``target``."""
    model, data, width, height, labels = pickle.loads(sys.stdin.buffer.read())
    model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
    model.vis.global_.offheight = max(model.vis.global_.offheight, height)
    mujoco.mj_forward(model, data)
    camera = _camera(model, data, width / height)
    with mujoco.Renderer(model, height=height, width=width) as renderer:
        renderer.update_scene(data, camera=camera)
        image = renderer.render()
    Path(target).write_bytes(_png(image))
    view_width = 2.0 * camera.distance * math.tan(math.radians(model.vis.global_.fovy) / 2.0) * width / height
    pixels = [(text, *_project(model, camera, np.array(xyz), width, height)) for text, xyz in labels]
    Path(target).with_suffix(".json").write_text(json.dumps({"width_m": view_width, "labels": pixels}),
                                                 encoding="utf-8")


if __name__ == "__main__":
    (_video_child if sys.argv[1] == "video" else _child)(sys.argv[2])
