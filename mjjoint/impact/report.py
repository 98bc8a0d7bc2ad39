"""What an impact run writes: the history CSV, the JSON summary, the figures, and the NBDL comparison.

The comparison with the NBDL 15 g frontal volunteers (``mjjoint/data/neck/nbdl_15g``) is a validation only:
nothing of the model is fitted to it. The model is passive (no muscles): the volunteers were tensed, so it is
expected to differ; the summary says by how much, the model and the volunteers always over the same window (the
model's rows: the results before the validity horizon, or the whole run flagged not results): the head rotation at
the window's end and the peaks inside it, their ratio and time difference, and where the model lies against
mean ± 1 SD (:func:`rotation_against`, :func:`nbdl_comparison`); one volunteer (``--nbdl-subject``) the same way.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import numpy as np

from mjjoint.errors import InputError
from mjjoint.impact.criteria import criteria_sources, impact_direction, load_criteria, nic, nij
from mjjoint.impact.failure import element_margins, lowest_margin
from mjjoint.impact.figures import criteria_figure, kinematics_figure, levels_figure, margins_figure, volunteers_figure
from mjjoint.impact.pulse import Pulse
from mjjoint.impact.run import (
    DIVERGED_ACCELERATION_G,
    DIVERGED_HEAD_ROTATION_DEG,
    DIVERGED_ROTATION_DEG,
    ImpactResult,
    measured_setting,
    setting_name,
)
from mjjoint.impact.validity import rows_before
from mjjoint.impact.volunteers import SEVERITIES, Severity, read_volunteers, severity_of_pulse
from mjjoint.output.files import write_files_atomic
from mjjoint.resources import data_path
from mjjoint.units import STANDARD_GRAVITY

__all__ = ["DATA_ROLES", "DIVERGENCE_RULE", "NBDL_CORRIDORS", "NBDL_PULSE", "NBDL_SUBJECTS", "OUTPUT_FILES",
           "RATIO_FLOOR_DEG", "REFERENCE_FILES", "VOLUNTEER_FILES", "WHOLE_RUN_NOTE", "nbdl_comparison", "nbdl_subject",
           "read_corridors", "rotation_against", "summary", "valid_rows", "write_outputs"]

NBDL_PULSE = "neck/nbdl_15g/pulse_t1_mean.csv"
NBDL_CORRIDORS = "neck/nbdl_15g/head_corridors.csv"
NBDL_SUBJECTS = ("1635", "1636", "1637", "1638", "1639", "1641", "1644")
"""The NBDL volunteers' PIDs in the shipped data."""


def _read_data_csv(name: str) -> dict[str, np.ndarray]:
    lines = [ln for ln in data_path(name).read_text(encoding="utf-8").splitlines() if ln and not ln.startswith("#")]
    header = lines[0].split(",")
    table = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]])
    return {h: table[:, i] for i, h in enumerate(header)}


def nbdl_subject(pid: str) -> tuple[Pulse, np.ndarray, np.ndarray]:
    """One NBDL volunteer: their T1 pulse (SI; ``az`` SAE-downward, the negative of ``t1_subjects.csv``'s
    superior-positive z, ``mjjoint/data/neck/nbdl_15g/README.md``), and the times [s] and head rotation [deg]
    measured."""
    if pid not in NBDL_SUBJECTS:
        raise InputError("pid", f"one of {NBDL_SUBJECTS}", pid)
    t1 = _read_data_csv("neck/nbdl_15g/t1_subjects.csv")
    head = _read_data_csv("neck/nbdl_15g/head_rotation_subjects.csv")
    t = t1["t_ms"] * 1e-3
    g = STANDARD_GRAVITY
    pulse = Pulse(t, t1[f"t1_ax_g.{pid}"] * g, -t1[f"t1_az_g.{pid}"] * g, np.radians(t1[f"t1_rot_deg.{pid}"]),
                  f"NBDL PID {pid}")
    return pulse, head["t_ms"] * 1e-3, head[f"head_rot_deg.{pid}"]

def read_corridors(severity: Severity | None = None) -> dict[str, np.ndarray]:
    """The NBDL head corridors of ``severity`` (default 15 g; :data:`mjjoint.impact.volunteers.SEVERITIES`): mean,
    lower, upper per signal; ``t`` in s; rotation deg, x mm, acceleration g."""
    out = _read_data_csv(NBDL_CORRIDORS if severity is None else f"{severity.folder}/head_corridors.csv")
    out["t"] = out.pop("t_ms") * 1e-3
    return out


RATIO_FLOOR_DEG = 1.0
"""Below this measured head rotation [deg] no model/measured ratio is given (the ratio of two near-zero angles)."""


def rotation_against(t: np.ndarray, rot: np.ndarray, t_ref: np.ndarray, rot_ref: np.ndarray, who: str) -> dict:
    """The model's head rotation ``rot`` [deg] at times ``t`` [s] against a measured one (``who``: its name in the
    keys), both over the same window, the model's rows ``[0, t[-1]]``: at the window's end (the measured curve
    interpolated there) and their peaks inside the window; and the measured curve's peak over its whole test
    (context: outside the window where the model's rows end before it). A peak is the value of largest magnitude,
    with its sign (:func:`_peak_index`), as for every other peak in the summary."""
    end = float(t[-1])
    inside = t_ref <= end + 1e-12
    i, w = _peak_index(rot), _peak_index(rot_ref)
    j = int(np.argmax(np.where(inside, np.abs(rot_ref), -np.inf)))
    at_end = float(np.interp(end, t_ref, rot_ref))
    ratio = f"ratio_model_to_{who}"

    def divided(a: float, b: float) -> float | None:
        return a / b if abs(b) >= RATIO_FLOOR_DEG else None

    return {
        "window_s": [0.0, end],
        "at_window_end": {"t_s": end, "model_deg": float(rot[-1]), f"{who}_deg": at_end,
                          ratio: divided(float(rot[-1]), at_end)},
        "peak_in_window": {"model_deg": float(rot[i]), "model_time_s": float(t[i]), f"{who}_deg": float(rot_ref[j]),
                           f"{who}_time_s": float(t_ref[j]), ratio: divided(float(rot[i]), float(rot_ref[j])),
                           "time_difference_s": float(t[i] - t_ref[j])},
        f"{who}_whole_test_peak": {"deg": float(rot_ref[w]), "time_s": float(t_ref[w])},
        "note": "both over the same window (window_s, the model's rows): at its end and the peaks inside it (a peak: "
                "the value of largest magnitude, with its sign); no ratio (null) where the measured rotation is below "
                f"{RATIO_FLOOR_DEG:g} deg",
    }


def nbdl_comparison(columns: dict[str, np.ndarray], corridors: dict[str, np.ndarray]) -> dict:
    """The model's head rotation against the volunteers' mean (:func:`rotation_against`, with mean ± 1 SD where
    the mean peaks in the window) and the head's x acceleration minimum, both over the model's rows."""
    t, ct = columns["t"], corridors["t"]
    rotation = rotation_against(t, columns["head_rot_deg"], ct, corridors["head_rot_deg.mean"], "volunteers_mean")
    peak = rotation["peak_in_window"]
    j = int(np.argmin(np.abs(ct - peak["volunteers_mean_time_s"])))
    lo, hi = float(corridors["head_rot_deg.lower"][j]), float(corridors["head_rot_deg.upper"][j])
    peak.update(volunteers_mean_minus_sd_deg=lo, volunteers_mean_plus_sd_deg=hi,
                model_inside_mean_pm_sd=lo <= peak["model_deg"] <= hi)
    inside = ct <= t[-1] + 1e-12
    k = int(np.argmin(np.where(inside, corridors["head_ax_g.mean"], np.inf)))
    ax_g = columns["head_ax"] / STANDARD_GRAVITY
    a = int(np.argmin(ax_g))
    return {
        "fit_or_proof": "proof (validation only; nothing fitted to the NBDL data)",
        "head_rotation": rotation,
        "head_x_acceleration_min_in_window_g": {
            "model": float(ax_g[a]), "model_time_s": float(t[a]),
            "volunteers_mean": float(corridors["head_ax_g.mean"][k]), "volunteers_time_s": float(ct[k]),
            "ratio_model_to_mean": float(ax_g[a] / corridors["head_ax_g.mean"][k])
            if corridors["head_ax_g.mean"][k] != 0.0 else None},
        "simulated_until_s": float(t[-1]),
    }


DATA_ROLES = (
    {"data": "Nightingale et al. 2002 and 2007 O-C2 flexibility tests (mjjoint/data/neck/upper_neck)",
     "role": "fit: the lumped C0-C2 hinge is built from the 2002 means to 2 N m; a two-joint upper neck's C0-C1 and "
             "C1-C2 laws are calibrated on the mean of both series over 0-3.5 N m (two_joint_calibration.json)"},
    {"data": "Panjabi et al. 1988 C0-C1 and C1-C2 ranges of motion at 1.5 N m (mjjoint/data/neck/upper_neck)",
     "role": "fit (two-joint upper neck only): the split of the O-C2 rotation between its joints, an assumption "
             "beyond 1.5 N m"},
    {"data": "AMMR C1 mass, inertia and joint places (mjjoint/data/neck/upper_neck/c1_ammr.json)",
     "role": "parameters (two-joint upper neck only): not fitted to any response"},
    {"data": "AMMR head mass and inertia, Chancey et al. 2007 and Beier et al. 1979 for its centre of mass "
             "(mjjoint/data/neck/head.json)", "role": "parameters (anthropometry): not fitted to any response"},
    {"data": "the lower neck's tissue constants", "role": "the scene's own (a fit, if any, is listed in the "
                                                          "scene's mjjoint_fitted_on; the assumptions say which)"},
    {"data": "Mattucci et al. 2012/2015 ligament failure tests (mjjoint/data/neck/ligament_failure.csv)",
     "role": "failure forces for the margins only: neither fit nor proof"},
    {"data": "FMVSS 208 Nij intercepts (Hybrid III 50th male), Bostrom et al. 1996 NIC",
     "role": "criteria: computed, Nij against a dummy's intercepts, NIC not judged"},
    *({"data": f"NBDL {s.label} frontal volunteers (mjjoint/data/{s.folder})", "role": "proof only: nothing is "
                                                                                       "fitted to them"}
      for s in SEVERITIES.values()),
)
"""Which data the head-neck run rests on, and whether each was fitted, is a parameter, or is proof."""


def _nic_entry(c: dict[str, np.ndarray], settings: dict, sources: dict) -> dict:
    window = settings["window_ms"] * 1e-3
    value, when, _ = nic(c["t"], c["T1_ax_local"], c["OC_ax_local"], coefficient=settings["coefficient_m"],
                         window=window) if c["t"].size > 1 else (None, None, None)  # one row: no NIC
    direction = impact_direction(c["T1_ax_local"])
    why = {"rear": "a rear pulse, but the threshold (15 m^2/s^2 proposed) is not verified",
           "frontal": "a frontal pulse: NIC is a rear-impact criterion",
           "none": "no anteroposterior pulse: NIC is a rear-impact criterion"}[direction]
    return {"max_m2_s2": value, "time_s": when, "window_s": window, "impact_direction": direction,
            "threshold_m2_s2": settings["threshold_m2_s2"], "judged": False, "not_judged_because": why,
            **sources["nic"]}


DIVERGENCE_RULE = (f"diverged: the run left physics and was stopped at stopped_at_s (that row dropped, the rows before "
                   f"kept): a non-finite value, MuJoCo's accelerations reset, a level beyond {DIVERGED_ROTATION_DEG:g} "
                   f"deg from home, the head or the C0-C2 hinge beyond {DIVERGED_HEAD_ROTATION_DEG:g} deg, or "
                   f"the head's acceleration beyond {DIVERGED_ACCELERATION_G:g} g (mjjoint.impact.run)")

WHOLE_RUN_NOTE = ("NOT RESULTS: the same figures over the whole run, past the validity horizon (valid_until_s), where "
                  "the model describes nothing it was fitted or checked for; kept for diagnosis only")


def valid_rows(result: ImpactResult) -> int:
    """How many rows of ``result`` lie before its validity horizon (at least the first, the rest state)."""
    return rows_before(result.columns["t"], None if result.validity is None else result.validity.valid_until)


def _peak_index(values: np.ndarray) -> int:
    """Where ``values`` has its peak: the value of largest magnitude (flexion or extension; the one definition of a
    peak in the summary, the terminal and the NBDL comparison, docs/CHAIN.md §8)."""
    return int(np.argmax(np.abs(values)))


def _signed_peak(values: np.ndarray) -> float:
    """The value of largest magnitude, with its sign."""
    return float(values[_peak_index(values)])


def _figures(c: dict[str, np.ndarray], level_names: tuple[str, ...], corridors: dict[str, np.ndarray] | None,
             subject: tuple[str, np.ndarray, np.ndarray] | None = None) -> dict:
    """The peaks, loads, criteria, per-level rotations and element margins over the rows of ``c``."""
    intercepts, nic_settings = load_criteria()
    sources = criteria_sources()
    n = nij(c["t"], c["Fz"], c["My"], intercepts)
    i = _peak_index(c["head_rot_deg"])
    levels = {name: float(np.max(np.abs(c[f"L{k}.rot_deg"]))) for k, name in enumerate(level_names, 1)}
    margins = element_margins(c, level_names)
    out = {
        "until_s": float(c["t"][-1]),
        "head": {"rotation_peak_deg": float(c["head_rot_deg"][i]), "rotation_peak_time_s": float(c["t"][i]),
                 "angular_velocity_peak_rad_s": float(np.max(np.abs(c["head_omega"]))),
                 "cg_acceleration_x_peak_g": _signed_peak(c["head_ax"]) / STANDARD_GRAVITY,
                 "cg_acceleration_z_peak_g": _signed_peak(c["head_az"]) / STANDARD_GRAVITY,
                 "axes": "laboratory X (anterior), Z (superior); rotation about +Y, flexion positive; the peaks "
                         "are the values of largest magnitude, with their sign"},
        "upper_neck": {"Fx_range_N": [float(c["Fx"].min()), float(c["Fx"].max())],
                       "Fz_range_N": [float(c["Fz"].min()), float(c["Fz"].max())],
                       "My_range_Nm": [float(c["My"].min()), float(c["My"].max())],
                       "c0c2_rotation_range_deg": [float(c["c0c2_rot_deg"].min()), float(c["c0c2_rot_deg"].max())],
                       "axes": "head axes at the occipital condyles, SAE J211 signs: Fz tension +, My flexion +"},
        "nij": {"value": n.value, "mode": n.mode, "time_s": n.time, "per_mode": n.per_mode,
                "intercepts": vars(intercepts), **sources["nij"],
                "note": "Hybrid III 50th male intercepts applied to a human-neck model: a label, not a tolerance"},
        "nic": _nic_entry(c, nic_settings, sources),
        "level_rotation_peak_deg": levels,
        "element_margins": {"levels": margins, "lowest": lowest_margin(margins),
                            "note": "margin = failure force / peak force (> 1: below the tests' mean failure "
                                    "force); failure force = mean peak force of Mattucci's quasi-static ligament "
                                    "tests of the element's level where that level has tests, else of all "
                                    "cervical levels (failure_basis says which, with n; "
                                    "mjjoint/data/neck/ligament_failure.csv); the posterior arch group = flavum + "
                                    "interspinous + 2 capsules (assumed) where the level has no capsule element "
                                    "of its own, else flavum + interspinous; the discs have no verified compressive "
                                    "failure data"},
    }
    if corridors is not None:
        out["nbdl"] = nbdl_comparison(c, corridors)
    if subject is not None:
        pid, t_measured, rot_measured = subject
        out["nbdl_subject"] = {"pid": pid, "fit_or_proof": "proof (validation only; nothing fitted to the NBDL data)",
                               **rotation_against(c["t"], c["head_rot_deg"], t_measured, rot_measured, "volunteer")}
    return out


def _accuracy(result: ImpactResult) -> dict:
    """The run's setting's measured accuracy (:data:`mjjoint.impact.run.SETTINGS`), or that it has none."""
    setting = measured_setting(result.integrator, result.timestep, result.step_safety)
    if setting is None:
        return {"setting": setting_name(result.integrator, result.timestep, result.step_safety),
                "stated_accuracy": None,
                "measured_deviation": None, "basis": "not measured: a setting outside mjjoint.impact.run.SETTINGS "
                                                     "(benchmarks/impact_precision.py measures more)"}
    return setting.as_dict()


def summary(result: ImpactResult, *, scene: str, pulse: str, corridors: dict[str, np.ndarray] | None,
            assumptions: list[str] | None = None, subject: tuple[str, np.ndarray, np.ndarray] | None = None) -> dict:
    """The JSON summary of an impact run (what a safety engineer reads first).

    Head kinematics, upper-neck loads, Nij and NIC with their sources (:mod:`mjjoint.impact.criteria`), per-level
    rotations, every element's margin to the failure force of its level (:mod:`mjjoint.impact.failure`) and the NBDL
    comparison when ``corridors`` are given, one volunteer's (``subject``: PID, times [s], head rotation [deg];
    :func:`nbdl_subject`) when given — all over the rows before the run's validity horizon
    (:mod:`mjjoint.impact.validity`; ``validity``), the same over the whole run under ``whole_run_not_results``
    (flagged, where the horizon cuts the run; None where it does not) —, which data are fitted and which are proof
    (:data:`DATA_ROLES`), the warnings (every range warning with its kind, subject, first time, value and limit)
    and ``assumptions`` (the scene's: :func:`mjjoint.impact.assumptions.scene_assumptions`).
    """
    c = result.columns
    k = valid_rows(result)
    valid = _figures({key: v[:k] for key, v in c.items()}, result.level_names, corridors, subject)
    whole = None
    if k < c["t"].size:
        whole = {"note": WHOLE_RUN_NOTE, **_figures(c, result.level_names, corridors, subject)}
    validity = (result.validity.as_json(float(c["t"][-1])) if result.validity is not None else
                {"valid_until_s": float(c["t"][-1]), "valid_to_the_end": True, "rule": "not judged"})
    out = {
        "scene": scene, "pulse": pulse,
        "settings": {"integrator": result.integrator, "timestep_s": result.timestep, "step_safety": result.step_safety,
                     "steps": result.steps,
                     "wall_s": result.wall_s, "simulated_s": float(c["t"][-1]),
                     "base_tracking_m_s2": result.base_tracking, "accuracy": _accuracy(result)},
        "start": {"stable": bool(result.start_omega2 > 0.0), "omega2_min_1_s2": result.start_omega2,
                  "residual": result.start_residual,
                  "note": "the static start with T1 held (mjjoint.impact.start): stable when its slowest mode has "
                          "omega^2 > 0; an unstable start is warned, the run still goes on from it"},
        "diverged": result.diverged, "stopped_at_s": result.stopped_at, "stop_reason": result.stop_reason,
        "divergence_rule": DIVERGENCE_RULE,
        "validity": validity,
        "results_until_s": valid.pop("until_s"),
        **valid,
        "whole_run_not_results": whole,
        "data": list(DATA_ROLES),
        "warnings": [w.as_dict() for w in result.warnings],
        "assumptions": (list(assumptions) if assumptions is not None else
                        ["not stated: the caller gave none (mjjoint.impact.assumptions.scene_assumptions)"]),
        "reference": "not run (mjjoint impact --reference: the dynamic reference, docs/CHAIN.md §8.1)",
    }
    return out


def _csv(columns: dict[str, np.ndarray]) -> str:
    names = list(columns)
    rows = np.column_stack([columns[k] for k in names])
    lines = ["# mjjoint impact history: SI (m, s, N, N m, rad, rad/s, rad/s^2, m/s^2) except the *_deg columns; "
             "laboratory axes X anterior, Z superior; head_rot_deg is the head's angle change, flexion positive; "
             "head_ax, head_az the head mass centre's kinematic acceleration; Fx, Fz, My at the occipital condyles "
             "in the head's axes (SAE J211: Fz tension positive, My flexion positive); T1_ax_local, OC_ax_local "
             "along T1's anterior axis (NIC's inputs); L<k>.<element> the element's force magnitude [N]",
             ",".join(names)]
    lines += [",".join(f"{v:.9g}" for v in row) for row in rows]
    return "\n".join(lines) + "\n"


OUTPUT_FILES = ("impact.csv", "summary.json", "kinematics.png", "criteria.png", "levels.png", "margins.png")
"""What :func:`write_outputs` writes."""

REFERENCE_FILES = ("reference.csv", "reference.png")
"""What ``--reference`` adds (``extra`` of :func:`write_outputs`); removed from the folder by a run without it."""

VOLUNTEER_FILES = ("volunteers.png",)
"""What a run compared with volunteers adds (the summary's ``volunteers``: every rated channel against its ARCGen
corridor, the ratings); removed from the folder by a run without them."""


def write_outputs(result: ImpactResult, out: Path, info: dict,
                  extra: dict[str, Callable[[Path], None]] | None = None,
                  progress: Callable[[int], None] | None = None) -> list[Path]:
    """Write :data:`OUTPUT_FILES` into ``out``, all or none (:func:`mjjoint.output.files.write_files_atomic`): the
    history, the summary ``info`` (:func:`summary`), the head against the NBDL corridors (where ``info`` has the
    comparison), the criteria's time histories, the per-level rotations and the per-level element margins, and
    :data:`VOLUNTEER_FILES` where ``info`` has ``volunteers`` (:func:`mjjoint.impact.ratings.volunteers_entry`); then
    ``extra`` (file name → its writer, e.g. :data:`REFERENCE_FILES`). The :data:`REFERENCE_FILES` and
    :data:`VOLUNTEER_FILES` not among them are removed (an older run's, which this run's summary does not
    describe). ``progress``, if given, is called with the number of files written so far (of ``len(OUTPUT_FILES) +
    len(extra)``, and one more with the volunteers). Returns the paths written."""
    out.mkdir(parents=True, exist_ok=True)
    corridors = read_corridors(severity_of_pulse(info["pulse"])) if "nbdl" in info else None
    text = {"impact.csv": _csv(result.columns), "summary.json": json.dumps(info, indent=1, default=float) + "\n"}
    writers: dict[str, Callable[[Path], None]] = {
        **{name: (lambda p, t=t: p.write_text(t, encoding="utf-8")) for name, t in text.items()},
        "kinematics.png": lambda p: kinematics_figure(result.columns, corridors, p, info),
        "criteria.png": lambda p: criteria_figure(result.columns, info, p),
        "levels.png": lambda p: levels_figure(result.columns, info, p),
        "margins.png": lambda p: margins_figure(info, p),
        **({"volunteers.png": lambda p: volunteers_figure(result.columns, read_volunteers(
            Path(info["volunteers"]["folder"]), info["volunteers"]["name"]), info, p)} if "volunteers" in info else {}),
        **(extra or {}),
    }
    if progress is not None:
        writers = {name: (lambda p, w=w, k=k: (w(p), progress(k))) for k, (name, w) in enumerate(writers.items(), 1)}
    stale = [out / name for name in (*REFERENCE_FILES, *VOLUNTEER_FILES) if name not in writers]
    return write_files_atomic({out / name: write for name, write in writers.items()}, remove=stale)
