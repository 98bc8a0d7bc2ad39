"""Transcribe the NBDL frontal volunteers from the public ARCGen repository into ``mjjoint/data/neck/nbdl_*``.

The source is ``IMMC-UWaterloo/ARCGen`` at commit :data:`COMMIT`, folder ``Data/NBDL <g>g Frontal/``: one MATLAB file
per signal, ``NBDL <g>g Frontal - <signal>.mat`` (``responseCurves(i).specId``, ``.data`` = [time ms, value]), and
``..._PointWiseAvg.mat`` (``pointAvg``, ``innerCorr``, ``outerCorr``: mean, mean − SD, mean + SD). Read with
:func:`scipy.io.loadmat`; numbers only are written (6 significant digits), each file with a header naming its
source, commit, units and transcription choices (the folders' README.md say more).

Writes, for each severity, :data:`SEVERITY_FILES` (the mean T1 pulse in ``eddy-pulse/1``, the T1 signals and head
rotation per volunteer, mean ± 1 SD of the head), the seven rated channels per volunteer (``channels/<channel>.csv``,
:data:`mjjoint.impact.volunteers.CHANNELS`) and their ARCGen corridors (``corridors/<channel>.csv``,
:mod:`mjjoint.tools.nbdl_corridors`).

The source's z is superior-positive (its head z relative to T1 falls 120–343 mm in flexion, and its z displacements
are the double integrals of its z accelerations): the rated channels keep it (the model's Z); the pulse's ``az``, SAE z
downward by the ``eddy-pulse/1`` format, is its negative (:func:`sae_z`); ``t1_subjects.csv`` keeps the source's
numbers and says so.

Units as read (checked, not stated in the source): time ms, accelerations g, displacements mm, head rotation deg,
head angular acceleration rad/s², T1 rotation deg at 15 g but **rad at 8 g** (its volunteers' T1 peaks at 0.16–0.29,
which as degrees would be a still T1; as radians 9–16.5°, the known NBDL 8 g T1 flexion): converted to deg here.

``python -m mjjoint.tools.nbdl ARCGEN_CHECKOUT`` (a folder holding ``Data/NBDL 8g Frontal/`` and
``Data/NBDL 15g Frontal/`` of that commit; git ``show`` them out of a clone: the repository's spreadsheets are not
needed).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path

import numpy as np

from mjjoint.errors import InputError
from mjjoint.impact.volunteers import CHANNELS, SEVERITIES, Severity
from mjjoint.output.files import write_text_atomic

__all__ = ["COMMIT", "REPOSITORY", "channel_curves", "main", "read_signal", "sae_z", "write_channels",
           "write_severity_files"]

REPOSITORY = "IMMC-UWaterloo/ARCGen"
COMMIT = "dc2b5d116e86366c9225e2ce4c33112d3a487c30"
"""The commit transcribed (2021-08-11, "Added Processed NBDL Data")."""

T1_ROTATION_IN_RADIANS = {"8g": True, "15g": False}
"""Whether the source's ``T1 YrotDisp`` of a severity is in rad (converted to deg) or already in deg."""

HEAD_DISPLACEMENT_RELATIVE_TO_T1 = {"8g": False, "15g": True}
"""Whether the source's ``Head XDisp`` and ``Head ZDisp`` of a severity are already relative to T1 (checked: at 15 g
each volunteer's equals the double integral of its head's minus T1's acceleration to 0.33 mm, x and z, while its
``T1 XDisp`` and ``T1 ZDisp`` reach 83–116 and 63–146 mm) or relative to the sled like ``T1 XDisp`` (8 g: the head's z
is the double integral of its own z acceleration to 0.18 mm, head − T1 that of the difference to 0.14 mm)."""

SEVERITY_FILES = ("pulse_t1_mean.csv", "t1_subjects.csv", "head_rotation_subjects.csv", "head_corridors.csv")
"""The T1 pulse and head files of each severity (``nbdl_15g/README.md``)."""


def read_signal(folder: Path, severity: Severity, signal: str) -> dict[str, np.ndarray]:
    """One source signal per volunteer: ``{"t_ms": times, PID: values}`` (the volunteers share the time grid)."""
    from scipy.io import loadmat

    path = folder / "Data" / f"NBDL {severity.key} Frontal" / f"NBDL {severity.key} Frontal - {signal}.mat"
    if not path.is_file():
        raise InputError(signal, f"the source file {path.name}", "missing", source=str(path.parent))
    curves = loadmat(path, squeeze_me=True, struct_as_record=False)["responseCurves"]
    out: dict[str, np.ndarray] = {}
    for curve in curves:
        data = np.asarray(curve.data, dtype=float)
        if "t_ms" in out and not np.array_equal(out["t_ms"], data[:, 0]):
            raise InputError(f"{signal}.{curve.specId}", "the other volunteers' time grid", "another",
                             source=str(path))
        out["t_ms"] = data[:, 0]
        out[str(curve.specId)] = data[:, 1]
    if tuple(k for k in out if k != "t_ms") != severity.pids:
        raise InputError(f"{signal}.specId", f"the volunteers {severity.pids}", tuple(out)[1:], source=str(path))
    return out


def _t1_rotation_deg(folder: Path, severity: Severity) -> dict[str, np.ndarray]:
    signal = read_signal(folder, severity, "T1 YrotDisp")
    if T1_ROTATION_IN_RADIANS[severity.key]:
        signal = {k: v if k == "t_ms" else np.degrees(v) for k, v in signal.items()}
    return signal


def channel_curves(folder: Path, severity: Severity) -> dict[str, dict[str, np.ndarray]]:
    """The rated channels per volunteer in the model's axes (:data:`mjjoint.impact.volunteers.CHANNELS`): head
    rotation, head x and z displacement relative to T1 (head − T1 where the source's head is relative to the sled,
    whose motion then cancels; the head's own where it is already relative to T1,
    :data:`HEAD_DISPLACEMENT_RELATIVE_TO_T1`), head x and z acceleration, head angular acceleration, T1 rotation
    (deg)."""
    def signal(name: str) -> dict[str, np.ndarray]:
        return read_signal(folder, severity, name)

    def relative_to_t1(axis: str) -> dict[str, np.ndarray]:
        head = signal(f"Head {axis}Disp")
        if HEAD_DISPLACEMENT_RELATIVE_TO_T1[severity.key]:
            return head
        t1 = signal(f"T1 {axis}Disp")
        return {k: v if k == "t_ms" else v - t1[k] for k, v in head.items()}

    sources: dict[str, Callable[[], dict[str, np.ndarray]]] = {
        "head_rot_deg": lambda: signal("Head YrotDisp"),
        "head_x_rel_t1_mm": lambda: relative_to_t1("X"),
        "head_z_rel_t1_mm": lambda: relative_to_t1("Z"),
        "head_ax_g": lambda: signal("Head XAccel"),
        "head_az_g": lambda: signal("Head ZAccel"),
        "head_alpha_rad_s2": lambda: signal("Head YrotAccel"),
        "t1_rot_deg": lambda: _t1_rotation_deg(folder, severity),
    }
    return {c.key: sources[c.key]() for c in CHANNELS}


def _number(v: float) -> str:
    return f"{float(v):.6g}"


def _table(header: list[str], columns: list[np.ndarray]) -> str:
    rows = np.column_stack(columns)
    return ",".join(header) + "\n" + "\n".join(",".join(_number(v) for v in row) for row in rows) + "\n"


def _source_line(severity: Severity) -> str:
    return (f"# source: {REPOSITORY} commit {COMMIT[:7]}, Data/NBDL {severity.key} Frontal/ (.mat files read with "
            f"scipy.io.loadmat by mjjoint.tools.nbdl); README.md")


def write_channels(folder: Path, severity: Severity, out: Path) -> list[Path]:
    """Write ``out/channels/<channel>.csv`` for every channel: ``t_ms`` and one column per volunteer (PID)."""
    written = []
    every = channel_curves(folder, severity)
    for channel in CHANNELS:
        curves = every[channel.key]
        path = out / "channels" / f"{channel.key}.csv"
        path.parent.mkdir(parents=True, exist_ok=True)
        text = (f"# NBDL {severity.label} frontal volunteers: {channel.label} per volunteer (PID); "
                f"{channel.transcription}\n{_source_line(severity)}\n"
                f"# units: t_ms ms, {channel.key} {channel.unit}\n"
                + _table(["t_ms", *severity.pids], [curves["t_ms"], *(curves[p] for p in severity.pids)]))
        write_text_atomic(path, text)
        written.append(path)
    return written


def sae_z(superior: np.ndarray) -> np.ndarray:
    """The SAE z component (downward, the ``eddy-pulse/1`` pulse's ``az``) of the source's superior-positive z
    (0 stays 0, not −0)."""
    return 0.0 - superior


def write_severity_files(folder: Path, severity: Severity, out: Path) -> list[Path]:
    """Write :data:`SEVERITY_FILES` for ``severity``: the pulse's ``az`` is :func:`sae_z` of the volunteers' mean T1
    z acceleration; ``t1_subjects.csv`` keeps the source's superior-positive z (its header says so)."""
    pids = severity.pids
    ax, az = read_signal(folder, severity, "T1 XAccel"), read_signal(folder, severity, "T1 ZAccel")
    rot = _t1_rotation_deg(folder, severity)
    t = ax["t_ms"]
    mean_ax, mean_az, mean_rot = (np.mean([s[p] for p in pids], axis=0) for s in (ax, az, rot))
    n, pid_text = len(pids), " ".join(pids)
    files = {
        "pulse_t1_mean.csv": (
            f"# eddy-pulse/1: the pointwise mean T1 pulse of the {n} NBDL {severity.label} frontal volunteers "
            f"(PID {pid_text}); README.md\n"
            "# frame: ax anterior (SAE x), az SAE z (downward), theta SAE +y (flexion positive); accelerations "
            "kinematic, lab frame moving with the initial sled speed; az = -(the source's superior-positive z) "
            "(README.md)\n"
            "# units: t=ms ax=g az=g theta=deg\n"
            + _table(["t", "ax", "az", "theta"], [t, mean_ax, sae_z(mean_az), mean_rot])),
        "t1_subjects.csv": (
            f"# NBDL {severity.label} frontal sled volunteers: T1 kinematics per subject (PID), public copy of "
            f"{REPOSITORY} (README.md)\n# axes: the source's numbers: t1_ax_g anterior, t1_az_g superior-positive "
            "(not SAE; the pulse's az is its negative), t1_rot_deg flexion positive\n"
            "# units: t_ms ms, t1_ax_g g, t1_az_g g, t1_rot_deg deg\n"
            + _table(["t_ms", *(f"{k}.{p}" for p in pids for k in ("t1_ax_g", "t1_az_g", "t1_rot_deg"))],
                     [t, *(s[p] for p in pids for s in (ax, az, rot))])),
    }
    head = read_signal(folder, severity, "Head YrotDisp")
    files["head_rotation_subjects.csv"] = (
        f"# NBDL {severity.label} frontal: head rotation (flexion positive) per volunteer (PID), public copy of "
        f"{REPOSITORY} (README.md)\n# units: t_ms ms, head_rot_deg deg\n"
        + _table(["t_ms", *(f"head_rot_deg.{p}" for p in pids)], [t, *(head[p] for p in pids)]))
    header, columns = ["t_ms"], [t]
    for key, signal in (("head_rot_deg", "Head YrotDisp"), ("head_x_mm", "Head XDisp"), ("head_ax_g", "Head XAccel")):
        averages = _point_wise(folder, severity, signal, t)
        header += [f"{key}.mean", f"{key}.lower", f"{key}.upper"]
        columns += averages
    files["head_corridors.csv"] = (
        f"# NBDL {severity.label} frontal: pointwise mean and mean +- 1 SD of the {n} volunteers, as in the public "
        "copy (README.md)\n# units: t_ms ms, head_rot_deg deg, head_x_mm mm, head_ax_g g\n"
        + _table(header, columns))
    written = []
    for name, text in files.items():
        out.mkdir(parents=True, exist_ok=True)
        write_text_atomic(out / name, text)
        written.append(out / name)
    return written


def _point_wise(folder: Path, severity: Severity, signal: str, t: np.ndarray) -> list[np.ndarray]:
    """The source's ``_PointWiseAvg`` of ``signal``: mean, mean − SD, mean + SD on the volunteers' grid ``t``."""
    from scipy.io import loadmat

    path = folder / "Data" / f"NBDL {severity.key} Frontal" / f"NBDL {severity.key} Frontal - {signal}_PointWiseAvg.mat"
    m = loadmat(path)
    out = []
    for name in ("pointAvg", "innerCorr", "outerCorr"):
        if not np.array_equal(m[name][:, 0], t):
            raise InputError(f"{signal}.{name}", "the volunteers' time grid", "another", source=str(path))
        out.append(m[name][:, 1])
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m mjjoint.tools.nbdl", description=__doc__.split("\n")[0])
    parser.add_argument("source", type=Path, help="a folder holding Data/NBDL <g>g Frontal/ of the ARCGen commit")
    args = parser.parse_args(argv)
    from mjjoint.tools.nbdl_corridors import write_corridors

    for severity in SEVERITIES.values():
        out = severity.path
        written = write_channels(args.source, severity, out) + write_severity_files(args.source, severity, out)
        written += write_corridors(out)
        for path in written:
            print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
