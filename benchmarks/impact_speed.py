"""Wall time of one 299 ms impact of the shipped head-neck scene (``assets/head_neck.xml``) under the shipped NBDL
15 g pulse, and the simulated-to-wall ratio, in one process (the machine's load hits them alike):

* ``table RK4``: the precise run (``run_impact``'s default, ``mjjoint impact --precise``), RK4 at 1e-5 s, T1's drive
  and the upper-neck hinge from the scene's drives (engine plugins with their own actuators, no Python in the step),
  recorded only at the pulse's rows;
* ``table Euler``: the same with MuJoCo's semi-implicit Euler at 1e-5 s (``--integrator Euler``), the fast run,
  with its deviation from the RK4 run.

``--profile`` first prints where a run's time goes, in one process: µs per step of RK4 and of semi-implicit Euler with
the drives (no outputs), MuJoCo's own per-stage timers of the default setting's RK4 step (``mjData.timer``), the
tissue plugin's and the tendons' share, ms per output row with the elements' law forces evaluated in Python or taken
from the plugin, and one Runge-Kutta stage split into MuJoCo's work, the plugin's and Python's (:func:`per_stage`).

``--sweep N`` also times an N-case impact sweep (pulse amplitudes 0.8 ... 1.2, Euler at 1e-5 s, the 299 ms impact) on
native threads against N single runs, and prints the largest difference of the cases' peak head rotations.

``--convergence`` also runs RK4 at 2e-5, 1.5e-5, 1.25e-5, 1e-5, 5e-6 s and Euler at 1e-5, 5e-6 s and prints each
one's largest deviation of the head rotation, the upper-neck Fz and My and the peak rotation from the finest RK4 run,
and its wall time (the engine's dt convergence, docs/VALIDATION.md §7). Run:
``python benchmarks/impact_speed.py [--convergence]``; it prints the default run's wall time by part (scene load, static
start, steps, output rows), the impact sweep's scaling (:func:`scaling`: ``cases_per_s`` and ``impact_sweep_scaling``,
cases per second on a worker process per core against one core), and its last line is ``impact_wall_s: T``, the wall
time of a run at ``mjjoint impact``'s default setting (:data:`mjjoint.impact.run.DEFAULT_SETTING`, chosen by
``benchmarks/impact_precision.py``; the whole run_impact: static start, steps, outputs), the least of :data:`REPEATS`
runs interleaved with the other settings' (:func:`interleaved`; the precise RK4 1e-5 s run's, the fixed run's and the
Euler run's are the lines before, ``impact_wall_s_precise``, ``impact_wall_s_fixed`` and ``impact_wall_s_euler``).
It also runs the muscled scene (``assets/head_neck_muscle.xml``) at the fixed and the default setting: its run stops
where the neck folds (the line says when), and ``impact_wall_s_muscle`` is the default run's wall time.
``--scaling-only`` runs only the sweep's scaling.
"""

import ctypes
import json
import os
import resource
import sys
import tempfile
import time
import warnings
from pathlib import Path

import mujoco
import numpy as np
from plugin_cost import passive_us

from mjjoint.engine.scene import Scene
from mjjoint.impact.pulse import Pulse, read_pulse
from mjjoint.impact.report import NBDL_PULSE, summary
from mjjoint.impact.run import (
    DEFAULT_SETTING,
    DEFAULT_TIMESTEP,
    FIXED_SETTING,
    PRECISE_SETTING,
    ImpactCase,
    RangeWarning,
    run_impact,
    setting_name,
)
from mjjoint.native import library
from mjjoint.resources import data_path, scene_path
from mjjoint.sweep.impact_run import run_impact_sweep
from mjjoint.sweep.impact_spec import SCHEMA, parse_impact_sweep

STEPS = (2e-5, 1.5e-5, 1.25e-5, 1e-5, 5e-6)
"""RK4 time steps of ``--convergence`` [s] (Euler: the last two)."""
KEYS = ("head_rot_deg", "Fz", "My")
REPEATS = 3
"""Runs of each setting, interleaved; its wall time is the least (:func:`interleaved`)."""


def impact(timestep: float = DEFAULT_TIMESTEP, integrator: str = "RK4", safety: float | None = None,
           scene_name: str = "head_neck.xml"):
    pulse = read_pulse(data_path(NBDL_PULSE))
    scene = Scene(str(scene_path(scene_name)))
    start = time.perf_counter()
    result = run_impact(scene, pulse, timestep=timestep, integrator=integrator, step_safety=safety)
    return result, time.perf_counter() - start


def deviation(c: dict, ref: dict) -> str:
    dev = {k: float(np.max(np.abs(c[k] - ref[k]))) for k in KEYS}
    i, j = int(np.argmax(c["head_rot_deg"])), int(np.argmax(ref["head_rot_deg"]))
    return (f"head rotation {dev['head_rot_deg']:.3g} deg, Fz {dev['Fz']:.3g} N, My {dev['My']:.3g} N m; peak "
            f"rotation {c['head_rot_deg'][i]:.4f} deg at {c['t'][i] * 1e3:.1f} ms (reference "
            f"{ref['head_rot_deg'][j]:.4f} at {ref['t'][j] * 1e3:.1f})")


def figures(result) -> dict[str, float]:
    """The figures docs/VALIDATION.md §7 states (peaks, their times, ranges, Nij, NIC, per-level peaks)."""
    s, c = summary(result, scene="", pulse="", corridors=None), result.columns
    s = s["whole_run_not_results"] or s  # the engine's accuracy over the whole run (past the horizon: not results)
    out = {"peak head rotation [deg]": s["head"]["rotation_peak_deg"],
           "its time [ms]": s["head"]["rotation_peak_time_s"] * 1e3,
           "largest head CG x deceleration [g]": float(c["head_ax"].min()) / 9.80665}
    for key, unit in (("Fz", "N"), ("Fx", "N"), ("My", "N m"), ("c0c2_rotation", "deg")):
        name = f"{key}_range_{unit.replace(' ', '')}" if key != "c0c2_rotation" else "c0c2_rotation_range_deg"
        lo, hi = s["upper_neck"][name]
        out[f"{key} min [{unit}]"], out[f"{key} max [{unit}]"] = lo, hi
    out["Nij"] = s["nij"]["value"]
    out["NIC [m2/s2]"] = s["nic"]["max_m2_s2"]
    out.update({f"{k} rotation peak [deg]": v for k, v in s["level_rotation_peak_deg"].items()})
    return out


def interleaved(settings: dict[str, dict], repeats: int = REPEATS) -> dict[str, tuple]:
    """Each setting's run (:func:`impact`'s keywords) ``repeats`` times, the settings taking turns, and its least
    wall time: what the code costs, the machine's neighbours' share least (on this shared virtual machine one
    setting's wall time varies by half from run to run). Each repeat's columns are checked to be the first's, bit for
    bit; prints every run's wall time."""
    walls: dict[str, list[float]] = {name: [] for name in settings}
    results: dict = {}
    for _ in range(repeats):
        for name, kwargs in settings.items():
            result, wall = impact(**kwargs)
            walls[name].append(wall)
            first = results.setdefault(name, result)
            if any(not np.array_equal(first.columns[k], result.columns[k], equal_nan=True) for k in first.columns):
                raise SystemExit(f"{name}: a repeated run's columns differ from the first's")
    for name, w in walls.items():
        print(f"wall times of {repeats} interleaved runs, {name}: {', '.join(f'{v:.2f}' for v in w)} s")
    return {name: (results[name], min(walls[name])) for name in settings}


def line(label: str, result, wall: float) -> float:
    simulated = float(result.columns["t"][-1])
    named = setting_name(result.integrator, result.timestep, result.step_safety)
    print(f"{label:12s} {simulated * 1e3:.0f} ms simulated, {named}, "
          f"{result.steps} steps: wall {wall:.2f} s, {wall / result.steps * 1e6:.1f} us per step (outputs at "
          f"{len(result.columns['t'])} rows included), simulated/wall {simulated / wall:.3f}")
    return wall


def stage_timers(case: ImpactCase, n: int) -> dict[str, float]:
    """MuJoCo's own per-stage timers (``mjData.timer``, ``mjtTimer``; they count only while the timer callback
    ``mjcb_time`` is installed, MuJoCo's "Simulation" chapter) over ``n`` steps of ``case``, µs per step; the
    clock is the compiled library's (a Python callback would cost more than the short stages it times)."""
    m, d = case.scene.model, case.scene.data
    for t in d.timer:
        t.duration, t.number = 0.0, 0
    clock = library().mjjoint_clock_us
    clock.restype = ctypes.c_double
    case.arm()
    mujoco.set_mjcb_time(clock)
    try:
        for _ in range(n):
            mujoco.mj_step(m, d)
    finally:
        mujoco.set_mjcb_time(None)
        case.arm(False)
    names = ("step", "forward", "position", "pos_kinematics", "pos_inertia", "pos_collision", "pos_make",
             "pos_project", "velocity", "actuation", "constraint")
    print(f"profile: MuJoCo's stage timers, {case.integrator} step, drive from the pulse table (µs per step):")
    per_step = {}
    for name in names:
        t = d.timer[list(mujoco.mjTIMERSTRING).index(name)]
        per_step[name] = t.duration / n
        print(f"  {name:15s} {t.duration / n:6.1f}  ({t.number / n:.0f} per step)")
    print("  (velocity = mj_fwdVelocity: the tissue plugin's Eq 2.1 forces in mj_passive, the bias forces; "
          "constraint = the Newton solver on the facets' equalities)")
    return per_step


def per_stage(case: ImpactCase, timers: dict[str, float], row_s: float) -> None:
    """One Runge-Kutta stage of ``case``'s step split into MuJoCo's own work, the tissue plugin's and Python's (the
    output rows, spread over the stages between two rows), µs: MuJoCo's stage timers per step (:func:`stage_timers`)
    over the step's four stages, the plugin's share of ``mj_passive`` (``benchmarks/plugin_cost.py``, at the case's
    current state) taken out of the velocity stage, and ``row_s``, one output row's wall time."""
    m, d = case.scene.model, case.scene.data
    mujoco.mj_forward(m, d)
    passive, floor = passive_us(m, d, calls=500)
    plugin = passive - floor
    stages = timers["forward"] / 4
    stage = {k: timers[k] / 4 for k in ("position", "velocity", "actuation", "constraint")}
    stage["velocity"] -= plugin
    other = timers["step"] / 4 - sum(stage.values()) - plugin  # acceleration, RK4's sums, checks, sensors
    python = row_s * 1e6 / (case.steps_to(1)[0] * 4)
    print(f"profile: one RK4 stage ({stages:.1f} us of forward evaluation, {timers['step'] / 4:.1f} us of the step): "
          f"MuJoCo {sum(stage.values()) + other:.1f} us (position {stage['position']:.1f}, velocity without the "
          f"plugin {stage['velocity']:.1f}, actuation {stage['actuation']:.1f}, constraint {stage['constraint']:.1f}, "
          f"the rest {other:.1f}), the tissue plugin {plugin:.1f} us (mj_passive {passive:.2f} against "
          f"{floor:.2f} returning at once), Python {python:.2f} us (one output row {row_s * 1e3:.3f} ms over the "
          f"{case.steps_to(1)[0]} steps x 4 stages between two rows)")


def profile(n: int = 3000) -> None:
    """Where the time goes (module docstring)."""
    pulse = read_pulse(data_path(NBDL_PULSE))
    for integrator in ("RK4", "Euler"):
        case = ImpactCase(Scene(str(scene_path("head_neck.xml"))), pulse, integrator=integrator)
        m, d = case.scene.model, case.scene.data
        case.arm()
        start = time.perf_counter()
        for _ in range(n):
            mujoco.mj_step(m, d)
        wall = time.perf_counter() - start
        case.arm(False)
        print(f"profile: {integrator:5s} step, the scene's drives: {wall / n * 1e6:.1f} us per step "
              f"({wall / n * 29900:.2f} s for the 299 ms impact)")
    timed = ImpactCase(Scene(str(scene_path("head_neck.xml"))), pulse, timestep=FIXED_SETTING.timestep)
    timers = stage_timers(timed, n)
    case = ImpactCase(Scene(str(scene_path("head_neck.xml"))), pulse)
    m, d = case.scene.model, case.scene.data
    mujoco.mj_forward(m, d)
    for name, call in (("mj_passive (the tissue plugin and MuJoCo's passive forces)", mujoco.mj_passive),
                       ("mj_fwdPosition", mujoco.mj_fwdPosition), ("mj_tendon (36 tendons)", mujoco.mj_tendon)):
        start = time.perf_counter()
        for _ in range(n):
            call(m, d)
        print(f"profile: {name}: {(time.perf_counter() - start) / n * 1e6:.2f} us a call (4 calls per RK4 step)")
    scene = case.scene
    for native in (False, True):
        start = time.perf_counter()
        for _ in range(200):
            mujoco.mj_forward(scene.model, scene.data)
            scene.states(native_laws=native)
        wall = (time.perf_counter() - start) / 200
        how = "the plugin" if native else "Python (Jacobians per element)"
        print(f"profile: per-level states of one output row, law forces from {how}: {wall * 1e3:.2f} ms per row "
              f"({wall * 599:.2f} s for 599 rows)")
    start = time.perf_counter()
    for _ in range(200):
        case.record(0.0)
    wall = (time.perf_counter() - start) / 200
    print(f"profile: one whole output row (head, upper-neck loads, levels): {wall * 1e3:.2f} ms ({wall * 599:.2f} s)")
    per_stage(timed, timers, wall)


def breakdown() -> None:
    """The precise run's and the default setting's run's time by part: scene load, set-up (static start), steps
    (MuJoCo and the engine plugin: no Python), output rows (Python but for ``mj_forward``); wall, and the CPU time's
    Python share (set-up and rows: what the machine's load changes less)."""
    pulse = read_pulse(data_path(NBDL_PULSE))
    for setting in (PRECISE_SETTING, FIXED_SETTING, DEFAULT_SETTING):
        start, cpu0 = time.perf_counter(), time.process_time()
        scene = Scene(str(scene_path("head_neck.xml")))
        loaded = time.perf_counter()
        case = ImpactCase(scene, pulse, timestep=setting.timestep, integrator=setting.integrator,
                          step_safety=setting.safety)
        ready, cpu_ready = time.perf_counter(), time.process_time()
        m, d = scene.model, scene.data
        stepping = recording = cpu_steps = bounding = 0.0
        case.arm()
        for k in range(1, len(case.rows)):
            tb = time.perf_counter()
            n, m.opt.timestep = case.steps_to(k)
            t0, c0 = time.perf_counter(), time.process_time()
            bounding += t0 - tb
            mujoco.mj_step(m, d, n)
            case.steps += n
            t1, c1 = time.perf_counter(), time.process_time()
            case.row_done(k)
            stepping, cpu_steps = stepping + t1 - t0, cpu_steps + c1 - c0
            recording += time.perf_counter() - t1
        case.result(stepping + recording + bounding)
        cpu = time.process_time() - cpu0
        rows = len(case.rows) - 1
        print(f"breakdown, {setting.name}: scene load {loaded - start:.2f} s, set-up (static start, row 0) "
              f"{ready - loaded:.2f} s, {case.steps} steps {stepping:.2f} s ({stepping / case.steps * 1e6:.1f} us per "
              f"step), {rows} output rows {recording:.2f} s ({recording / rows * 1e3:.2f} ms per row), the step's "
              f"stability bound {bounding:.2f} s ({bounding / rows * 1e3:.3f} ms per row); CPU "
              f"{cpu:.2f} s, of it steps {cpu_steps:.2f} s, Python (set-up, rows) {cpu - cpu_steps:.2f} s = "
              f"{(cpu - cpu_steps) / cpu:.0%} (set-up {cpu_ready - cpu0:.2f} s)")


def sweep(n: int) -> None:
    """An n-case sweep against n single runs (module docstring)."""
    amplitudes = np.linspace(0.8, 1.2, n).tolist()
    spec = parse_impact_sweep({"schema": SCHEMA, "integrator": "Euler", "parameter": [
        {"name": "pulse.amplitude", "values": amplitudes}]})
    description = json.loads(scene_path("head_neck.json").read_text())
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        _, records = run_impact_sweep(spec, description, Path(tmp) / "sweep.parquet")
        batch = time.perf_counter() - start
    start = time.perf_counter()
    singles = []
    base = read_pulse(data_path(NBDL_PULSE))
    for a in amplitudes:
        pulse = Pulse(base.t, base.ax * a, base.az * a, base.theta * a)
        singles.append(run_impact(Scene(str(scene_path("head_neck.xml"))), pulse, integrator="Euler"))
    single = time.perf_counter() - start
    dev = max(abs(r["out.head_rotation_peak_deg"] - s.columns["head_rot_deg"][np.argmax(np.abs(
        s.columns["head_rot_deg"]))]) for r, s in zip(records, singles, strict=True))
    print(f"sweep of {n} impacts (Euler 1e-5 s, 299 ms, one scene build shared by the cases): {batch:.2f} s, "
          f"{batch / n:.2f} s per case; {n} single runs (one shipped scene) {single:.2f} s; cases per second "
          f"{n / batch:.2f} against {n / single:.2f}; largest |peak head rotation difference| {dev:.3g} deg")


def scaling(n: int = 8, duration: float = 0.1, repeats: int = 2) -> None:
    """Impact sweep cases per second (:func:`mjjoint.sweep.impact_run.run_impact_sweep`, everything a case costs:
    its scene build, static start, steps and recorded rows, and the results file) on every core against one core:
    ``n`` cases (pulse amplitudes 0.8 ... 1.2) of the first ``duration`` s of the NBDL pulse at the impact's default
    setting, one native thread a chunk, a chunk per core. One core is this process pinned to one CPU, the chunks run
    in it one after another; every core is a worker process per CPU (their start included); best of ``repeats``,
    alternating.

    On a shared machine the wall-time ratio measures the scheduler as much as the code (Linux's autogroups share the
    CPUs between sessions, not processes: a session's second process gets no more CPU while the others are busy), so
    it also prints the CPU time over the wall time of both runs (the worker processes' included) and the load."""
    cores = sorted(os.sched_getaffinity(0))
    setting = FIXED_SETTING  # a sweep's steps are fixed (its spec's timestep)
    description = json.loads(scene_path("head_neck.json").read_text())
    spec = parse_impact_sweep({"schema": SCHEMA, "integrator": setting.integrator, "timestep": setting.timestep,
                               "duration": duration, "threads": 1, "chunk_size": -(-n // len(cores)), "parameter": [
                                   {"name": "pulse.amplitude", "values": np.linspace(0.8, 1.2, n).tolist()}]})

    def cpu() -> float:
        own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
        return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime

    walls: dict[int, list[tuple[float, float]]] = {1: [], len(cores): []}
    for _ in range(repeats):
        for workers in walls:
            os.sched_setaffinity(0, cores[:workers])  # the worker processes inherit it
            try:
                with tempfile.TemporaryDirectory() as tmp:
                    start, cpu0 = time.perf_counter(), cpu()
                    run_impact_sweep(spec, description, Path(tmp) / "sweep.parquet", workers=workers)
                    walls[workers].append((time.perf_counter() - start, cpu() - cpu0))
            finally:
                os.sched_setaffinity(0, cores)
    (one, one_cpu), (every, every_cpu) = min(walls[1]), min(walls[len(cores)])
    print(f"impact sweep, {n} cases x {duration * 1e3:g} ms of the NBDL pulse, {setting.name}, chunks of "
          f"{spec.chunk_size}: one core {n / one:.2f} cases/s ({one:.2f} s wall, CPU/wall {one_cpu / one:.2f}), "
          f"{len(cores)} worker processes {n / every:.2f} cases/s ({every:.2f} s wall, CPU/wall "
          f"{every_cpu / every:.2f}); load average {os.getloadavg()[0]:.1f}")
    print(f"cases_per_s: {n / every:.2f}")
    print(f"impact_sweep_scaling: {one / every:.2f} (on {len(cores)} cores; target >= {0.7 * len(cores):.1f})")


def main() -> None:
    if "--scaling-only" in sys.argv:
        scaling()
        return
    if "--sweep" in sys.argv:
        sweep(int(sys.argv[sys.argv.index("--sweep") + 1]))
    if "--profile" in sys.argv:
        profile()
    if "--convergence" in sys.argv:
        runs = {("RK4", dt): impact(dt) for dt in STEPS}
        runs.update({("Euler", dt): impact(dt, "Euler") for dt in STEPS[-2:]})
        finest = runs[("RK4", STEPS[-1])][0].columns
        for (integrator, dt), (r, wall) in runs.items():
            if (integrator, dt) != ("RK4", STEPS[-1]):
                print(f"{integrator} dt {dt:g} s vs RK4 {STEPS[-1]:g} s: {deviation(r.columns, finest)}; wall "
                      f"{wall:.2f} s")
    runs = interleaved({
        "precise": dict(), "fixed": dict(timestep=FIXED_SETTING.timestep, integrator=FIXED_SETTING.integrator),
        "default": dict(timestep=DEFAULT_SETTING.timestep, integrator=DEFAULT_SETTING.integrator,
                        safety=DEFAULT_SETTING.safety),
        "euler": dict(integrator="Euler"),
        "muscled fixed": dict(timestep=FIXED_SETTING.timestep, integrator=FIXED_SETTING.integrator,
                              scene_name="head_neck_muscle.xml"),
        "muscled default": dict(timestep=DEFAULT_SETTING.timestep, integrator=DEFAULT_SETTING.integrator,
                                safety=DEFAULT_SETTING.safety, scene_name="head_neck_muscle.xml")})
    (rk4, wall_rk4), (fixed, wall_fixed), (chosen, wall_chosen) = runs["precise"], runs["fixed"], runs["default"]
    (euler, wall_euler), (muscled_fixed, wall_muscled_fixed) = runs["euler"], runs["muscled fixed"]
    muscled, wall_muscled = runs["muscled default"]
    print("head_neck.xml, NBDL 15 g mean pulse, one process:")
    line("table RK4", rk4, wall_rk4)
    line("table Euler", euler, wall_euler)
    line("fixed", fixed, wall_fixed)
    line("default", chosen, wall_chosen)
    print("head_neck_muscle.xml (the muscled neck; its run stops where the neck folds), the same pulse:")
    line("fixed", muscled_fixed, wall_muscled_fixed)
    line("default", muscled, wall_muscled)
    muscled_ms = float(muscled.columns["t"][-1]) * 1e3
    print(f"muscled default: wall {wall_muscled / wall_muscled_fixed:.2f}x the fixed {FIXED_SETTING.name}; "
          f"{muscled_ms:.1f} ms simulated ({'stopped: ' + muscled.stop_reason if muscled.diverged else 'whole pulse'})")
    print(f"default setting {DEFAULT_SETTING.name} (within {DEFAULT_SETTING.accuracy:g} of range, measured "
          f"{DEFAULT_SETTING.measured:.3g}; benchmarks/impact_precision.py): wall {wall_chosen / wall_rk4:.2f}x the "
          f"precise RK4 1e-5 s, {wall_chosen / wall_fixed:.2f}x the fixed {FIXED_SETTING.name}; steps "
          f"{chosen.steps / fixed.steps:.2f}x")
    print(f"table Euler vs table RK4: {deviation(euler.columns, rk4.columns)}")
    fast, default = figures(euler), figures(rk4)
    print("the figures of docs/VALIDATION.md §7, Euler 1e-5 s / RK4 1e-5 s (largest |difference| per figure):")
    for key, v in default.items():
        print(f"  {key:40s} {fast[key]:10.4f} {v:10.4f}  diff {abs(fast[key] - v):.2g}")
    breakdown()
    scaling()
    print(f"impact_wall_s_euler: {wall_euler:.2f}")
    print(f"impact_wall_s_precise: {wall_rk4:.2f}")
    print(f"impact_wall_s_fixed: {wall_fixed:.2f}")
    print(f"impact_wall_s_muscle: {wall_muscled:.2f} ({muscled_ms:.1f} ms simulated)")
    print(f"impact_wall_s: {wall_chosen:.2f}")


def quietly(run) -> None:
    """``run()`` with the impact runs' range warnings (:class:`mjjoint.impact.run.RangeWarning`, the same lines on
    every run) recorded, not printed; one line on stderr says how many and where to see them (the speed figures are
    the point here, and the last stdout line stays ``impact_wall_s``)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", RangeWarning)
        run()
    ranges = [w for w in caught if issubclass(w.category, RangeWarning)]
    for w in caught:
        if not issubclass(w.category, RangeWarning):
            warnings.showwarning(w.message, w.category, w.filename, w.lineno)
    if ranges:
        distinct = len({str(w.message) for w in ranges})
        print(f"({len(ranges)} range warnings of the runs, {distinct} distinct, not shown: the model leaving its "
              "fitted range, the same on every run; `mjjoint impact assets/head_neck.xml --verbose` lists them)",
              file=sys.stderr)


if __name__ == "__main__":
    quietly(main)
