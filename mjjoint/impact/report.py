"""What an impact run writes: the history CSV, the JSON summary, the figures, and the NBDL comparison.

The comparison with the NBDL 15 g frontal volunteers (``mjjoint/data/neck/nbdl_15g``) is a validation only:
nothing of the model is fitted to it. The model is passive (no muscles): the volunteers were tensed, so it is
expected to differ; the summary says by how much (peak head rotation and its time, their ratio to the corridor's
mean and where the model lies against mean ± 1 SD).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from mjjoint.errors import InputError
from mjjoint.impact.criteria import load_criteria, nic, nij
from mjjoint.impact.pulse import G0, Pulse
from mjjoint.impact.run import ImpactResult
from mjjoint.output.files import write_text_atomic
from mjjoint.resources import data_path

__all__ = ["ASSUMPTIONS", "NBDL_CORRIDORS", "NBDL_PULSE", "NBDL_SUBJECTS", "element_failure", "failure_forces",
           "nbdl_comparison", "nbdl_subject", "read_corridors", "summary", "write_outputs"]

NBDL_PULSE = "neck/nbdl_15g/pulse_t1_mean.csv"
NBDL_CORRIDORS = "neck/nbdl_15g/head_corridors.csv"
NBDL_SUBJECTS = ("1635", "1636", "1637", "1638", "1639", "1641", "1644")
"""The NBDL volunteers' PIDs in the shipped data."""


def _table(name: str) -> dict[str, np.ndarray]:
    lines = [ln for ln in data_path(name).read_text(encoding="utf-8").splitlines() if ln and not ln.startswith("#")]
    header = lines[0].split(",")
    table = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]])
    return {h: table[:, i] for i, h in enumerate(header)}


def nbdl_subject(pid: str) -> tuple[Pulse, np.ndarray, np.ndarray]:
    """One NBDL volunteer: their T1 pulse (SI), and the times [s] and head rotation [deg] measured."""
    if pid not in NBDL_SUBJECTS:
        raise InputError("pid", f"one of {NBDL_SUBJECTS}", pid)
    t1, head = _table("neck/nbdl_15g/t1_subjects.csv"), _table("neck/nbdl_15g/head_rotation_subjects.csv")
    t = t1["t_ms"] * 1e-3
    pulse = Pulse(t, t1[f"t1_ax_g.{pid}"] * G0, t1[f"t1_az_g.{pid}"] * G0, np.radians(t1[f"t1_rot_deg.{pid}"]),
                  f"NBDL PID {pid}")
    return pulse, head["t_ms"] * 1e-3, head[f"head_rot_deg.{pid}"]

ASSUMPTIONS = (
    "passive neck: no muscles (the NBDL volunteers were tensed)",
    "lower neck: the paper's C7-T1 joint stacked C2-T1, scaled per level (not anatomy), osculating-circle facets, "
    "slack rule on; the paper's joint is 13-23x too stiff against segment tests (docs/VALIDATION.md)",
    "C0-C2: one lumped bilinear hinge from the mean of Nightingale et al. 2002 (female O-C2, to 2 N m), "
    "extrapolated beyond; no damping (none verified); a constant preload holds the head upright at rest",
    "head: AMMR mass and inertia; centre of mass partly assumed (mjjoint/data/neck/README.md)",
    "T1's translation applied at the model's T1 frame origin (the NBDL mount's position is not in the public copy); "
    "the pulse's accelerations taken as laboratory-frame and kinematic",
    "engine only: the dynamic reference's base excitation is pending (dt convergence instead)",
)


def read_corridors() -> dict[str, np.ndarray]:
    """The NBDL head corridors (mean, lower, upper per signal; ``t`` in s; rotation deg, x mm, acceleration g)."""
    out = _table(NBDL_CORRIDORS)
    out["t"] = out.pop("t_ms") * 1e-3
    return out


FAILURE_DATA = "neck/ligament_failure.csv"
FAILURE_GROUPS = {"anterior_longitudinal_ligament": (("anterior_longitudinal", 1.0),),
                  "posterior_longitudinal_ligament": (("posterior_longitudinal", 1.0),),
                  "posterior_arch_ligaments": (("ligamentum_flavum", 1.0), ("interspinous", 1.0), ("capsular", 2.0))}
"""Eddy's elements and the tested ligaments whose mean failure forces add up to theirs (the posterior arch group:
flavum, interspinous and both capsules, an assumption; the discs have no verified failure data)."""


def failure_forces() -> dict[str, float]:
    """Mean peak (failure) force [N] of each Eddy ligament element from the Mattucci tests (all cervical levels,
    the source's excluded curves left out; ``mjjoint/data/neck/ligament_failure.csv``)."""
    lines = [ln.split(",") for ln in data_path(FAILURE_DATA).read_text(encoding="utf-8").splitlines()
             if ln and not ln.startswith("#")][1:]
    by = {}
    for lig, _, _, excluded, force, _ in lines:
        if excluded == "0":
            by.setdefault(lig, []).append(float(force))
    return {element: sum(w * float(np.mean(by[lig])) for lig, w in parts) for element, parts in FAILURE_GROUPS.items()}


def element_failure(columns: dict[str, np.ndarray], level_names: tuple[str, ...]) -> dict:
    """Per level and ligament element: its peak force, the mean failure force and their ratio (≥ 1: past failure)."""
    failure = failure_forces()
    out = {}
    for k, name in enumerate(level_names, 1):
        out[name] = {}
        for element, limit in failure.items():
            key = f"L{k}.{element}"
            if key in columns:
                i = int(np.argmax(columns[key]))
                out[name][element] = {"peak_N": float(columns[key][i]), "time_s": float(columns["t"][i]),
                                      "failure_mean_N": limit, "ratio": float(columns[key][i] / limit)}
    return out


def nbdl_comparison(columns: dict[str, np.ndarray], corridors: dict[str, np.ndarray]) -> dict:
    """Peak head rotation of the model against the volunteers' mean (and mean ± 1 SD) and the head x acceleration."""
    t, rot = columns["t"], columns["head_rot_deg"]
    i = int(np.argmax(rot))
    j = int(np.argmax(corridors["head_rot_deg.mean"]))
    k = int(np.argmin(corridors["head_ax_g.mean"]))
    ax_g = columns["head_ax"] / G0
    a = int(np.argmin(ax_g))
    peak, mean_peak = float(rot[i]), float(corridors["head_rot_deg.mean"][j])
    lo, hi = float(corridors["head_rot_deg.lower"][j]), float(corridors["head_rot_deg.upper"][j])
    return {
        "fit_or_proof": "proof (validation only; nothing fitted to the NBDL data)",
        "head_rotation_peak_deg": {"model": peak, "volunteers_mean": mean_peak, "volunteers_mean_minus_sd": lo,
                                   "volunteers_mean_plus_sd": hi, "ratio_model_to_mean": peak / mean_peak,
                                   "model_inside_mean_pm_sd": lo <= peak <= hi},
        "head_rotation_peak_time_s": {"model": float(t[i]), "volunteers_mean": float(corridors["t"][j]),
                                      "difference": float(t[i] - corridors["t"][j])},
        "head_x_acceleration_min_g": {"model": float(ax_g[a]), "model_time_s": float(t[a]),
                                      "volunteers_mean": float(corridors["head_ax_g.mean"][k]),
                                      "volunteers_time_s": float(corridors["t"][k]),
                                      "ratio_model_to_mean": float(ax_g[a] / corridors["head_ax_g.mean"][k])},
        "simulated_until_s": float(t[-1]),
    }


def summary(result: ImpactResult, *, scene: str, pulse: str, corridors: dict[str, np.ndarray] | None) -> dict:
    """The JSON summary of an impact run (what a safety engineer reads first)."""
    c = result.columns
    intercepts, nic_settings = load_criteria()
    n = nij(c["t"], c["Fz"], c["My"], intercepts)
    window = nic_settings["window_ms"] * 1e-3
    nic_max, nic_t, _ = nic(c["t"], c["T1_ax_local"], c["OC_ax_local"], coefficient=nic_settings["coefficient_m"],
                            window=window) if c["t"].size > 1 else (math.nan, math.nan, None)
    i = int(np.argmax(np.abs(c["head_rot_deg"])))
    levels = {name: float(np.max(np.abs(c[f"L{k}.rot_deg"]))) for k, name in enumerate(result.level_names, 1)}
    out = {
        "scene": scene, "pulse": pulse,
        "settings": {"integrator": result.integrator, "timestep_s": result.timestep, "steps": result.steps,
                     "wall_s": result.wall_s, "simulated_s": float(c["t"][-1]),
                     "start_residual": result.start_residual, "base_tracking_m_s2": result.base_tracking},
        "unstable": result.unstable, "stopped_at_s": result.stopped_at,
        "head": {"rotation_peak_deg": float(c["head_rot_deg"][i]), "rotation_peak_time_s": float(c["t"][i]),
                 "angular_velocity_peak_rad_s": float(np.max(np.abs(c["head_omega"]))),
                 "cg_acceleration_x_peak_g": float(np.max(np.abs(c["head_ax"])) / G0),
                 "cg_acceleration_z_peak_g": float(np.max(np.abs(c["head_az"])) / G0)},
        "upper_neck": {"Fx_range_N": [float(c["Fx"].min()), float(c["Fx"].max())],
                       "Fz_range_N": [float(c["Fz"].min()), float(c["Fz"].max())],
                       "My_range_Nm": [float(c["My"].min()), float(c["My"].max())],
                       "c0c2_rotation_range_deg": [float(c["c0c2_rot_deg"].min()), float(c["c0c2_rot_deg"].max())]},
        "nij": {"value": n.value, "mode": n.mode, "time_s": n.time, "per_mode": n.per_mode,
                "intercepts": vars(intercepts),
                "note": "Hybrid III 50th male intercepts applied to a human-neck model"},
        "nic": {"max_m2_s2": nic_max, "time_s": nic_t, "window_s": window, "threshold": None,
                "note": "a rear-impact criterion, reported not judged; threshold not verified (data README)"},
        "level_rotation_peak_deg": levels,
        "element_failure": {"levels": element_failure(c, result.level_names),
                             "note": "mean peak force of Mattucci's quasi-static ligament tests, all cervical "
                                     "levels pooled (mjjoint/data/neck/ligament_failure.csv); the posterior arch "
                                     "group = flavum + interspinous + 2 capsules (assumed); discs: no verified "
                                     "failure data; the model's levels are the paper's scaled C7-T1 joint"},
        "warnings": result.warnings,
        "assumptions": list(ASSUMPTIONS),
        "reference": "pending: the dynamic reference has no base excitation yet; see the dt convergence in "
                     "docs/VALIDATION.md",
    }
    if corridors is not None:
        out["nbdl"] = nbdl_comparison(c, corridors)
    return out


def _csv(columns: dict[str, np.ndarray]) -> str:
    names = list(columns)
    rows = np.column_stack([columns[k] for k in names])
    lines = ["# mjjoint impact history: SI (m, s, N, N m, rad, rad/s, m/s^2) except the *_deg columns; head_rot_deg "
             "is the head's angle change, flexion positive; Fx, Fz, My at the occipital condyles (SAE J211: Fz "
             "tension positive, My flexion positive)", ",".join(names)]
    lines += [",".join(f"{v:.9g}" for v in row) for row in rows]
    return "\n".join(lines) + "\n"


def _kinematics_figure(c: dict[str, np.ndarray], corridors: dict[str, np.ndarray] | None, path: Path) -> None:
    fig = Figure(figsize=(11, 8), layout="constrained")
    axes = fig.subplots(2, 2)
    t = c["t"] * 1e3
    panels = [("head rotation (flexion +) [deg]", c["head_rot_deg"], "head_rot_deg", 1.0),
              ("head CG x acceleration [g]", c["head_ax"] / G0, "head_ax_g", 1.0),
              ("head CG x displacement [mm]: model rel. T1 origin (moved to 0); volunteers rel. sled",
               (c["head_x_rel_T1"] - c["head_x_rel_T1"][0]) * 1e3, "head_x_mm", 1.0)]
    for ax, (title, values, key, _) in zip(axes.flat, panels, strict=False):
        if corridors is not None:
            tc = corridors["t"] * 1e3
            ax.fill_between(tc, corridors[f"{key}.lower"], corridors[f"{key}.upper"], color="0.85",
                            label="NBDL volunteers, mean ± 1 SD")
            ax.plot(tc, corridors[f"{key}.mean"], color="0.4", lw=1, label="NBDL mean")
        ax.plot(t, values, color="C0", lw=1.5, label="model (passive)")
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("t [ms]")
        ax.legend(fontsize=7)
    ax = axes.flat[3]
    ax.plot(t, c["Fz"], label="Fz [N] (tension +)")
    ax.plot(t, c["Fx"], label="Fx [N]")
    ax2 = ax.twinx()
    ax2.plot(t, c["My"], color="C3", label="My [N m] (flexion +)")
    ax.set_title("upper-neck loads at the occipital condyles", fontsize=9)
    ax.set_xlabel("t [ms]")
    ax.legend(fontsize=7, loc="upper left")
    ax2.legend(fontsize=7, loc="upper right")
    fig.savefig(path, dpi=110)


def _levels_figure(c: dict[str, np.ndarray], names: tuple[str, ...], path: Path) -> None:
    fig = Figure(figsize=(10, 4), layout="constrained")
    left, right = fig.subplots(1, 2)
    t = c["t"] * 1e3
    peaks = [float(np.max(np.abs(c[f"L{k}.rot_deg"]))) for k in range(1, len(names) + 1)]
    left.bar(range(len(names)), peaks)
    left.set_xticks(range(len(names)), names)
    left.set_ylabel("peak |rotation| [deg]")
    left.set_title("per-level rotation (relative to the start)", fontsize=9)
    for k, name in enumerate(names, 1):
        right.plot(t, c[f"L{k}.rot_deg"], label=name)
    right.plot(t, c["c0c2_rot_deg"] - c["c0c2_rot_deg"][0], "k--", label="C0-C2")
    right.set_xlabel("t [ms]")
    right.set_ylabel("rotation [deg]")
    right.legend(fontsize=7)
    fig.savefig(path, dpi=110)


def write_outputs(result: ImpactResult, out: Path, info: dict) -> list[Path]:
    """Write ``impact.csv``, ``summary.json``, ``kinematics.png``, ``levels.png`` into ``out`` (each complete or
    not at all); returns the paths."""
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / "impact.csv", out / "summary.json", out / "kinematics.png", out / "levels.png"]
    write_text_atomic(paths[0], _csv(result.columns))
    write_text_atomic(paths[1], json.dumps(info, indent=1, default=float) + "\n")
    corridors = read_corridors() if "nbdl" in info else None
    for draw, path in ((lambda p: _kinematics_figure(result.columns, corridors, p), paths[2]),
                       (lambda p: _levels_figure(result.columns, result.level_names, p), paths[3])):
        tmp = path.with_name(path.stem + ".tmp.png")
        draw(tmp)
        tmp.replace(path)
    return paths
