"""Work–precision diagram of the NBDL impact: every integrator and time step against the dynamic reference.

For each MuJoCo integrator (:data:`INTEGRATORS`: RK4, semi-implicit Euler, implicitfast) at each time step of
:data:`TIMESTEPS` (5e-6 ... 2e-4 s) it runs the shipped head–neck scene (``assets/head_neck.xml``) under the
shipped NBDL 15 g mean pulse (:func:`mjjoint.impact.run.run_impact`, the whole run: static start, steps, output
rows) and compares every output column with the dynamic reference (:mod:`mjjoint_reference.head_neck.head_neck`, the
``mjjoint impact --reference`` machinery: :func:`mjjoint.check.impact.compare_impact`): the largest
``max |engine − reference|`` over the reference's range (floored by the head's scales, DESIGN.md §5; over the whole
299 ms every range is far above its floor), against the run's time (wall and CPU; the diagram and the choice of
the fastest use the CPU time, which a shared machine's load changes less than the wall time).

RK4 also runs with a step that follows its stability bound (:mod:`mjjoint.impact.step_bound`: at each output row
:data:`SAFETY` × the bound at the row's state, at most a cap, :data:`CAPS`; ``run_impact(step_safety=...)``), the
diagram's "bounded" line. Each setting within 1e-3 is run :data:`RETIMES` more times, interleaved, and ranked by its
least CPU time.

Two windows are judged, both printed:

* ``whole``: the whole 299 ms of the pulse (the benchmark's window, which the default is chosen on). Past the
  validity horizon (~80 ms, the C7–T1 disc past its law's rising branch) the model is no longer a neck, but it is
  still the same equations: a deviation there is still a numerical deviation of the engine from the reference;
* ``valid``: 0 – 80 ms (:data:`VALID_WINDOW_S`), the rows whose figures are results.

The reference takes ~6 min for the 299 ms on an idle core, so it is computed once (``--make-reference``) and cached in
``benchmarks/impact_reference_nbdl.csv`` with its fingerprint (``impact_reference_nbdl.json``: the SHA-256 of the
head–neck description the engine simulates, :func:`mjjoint.check.impact.head_neck_description`, and of the pulse
file; the reference's method, tolerance and wall time; benchmarks/README_reference.md). A cache whose fingerprint no
longer matches the scene or the pulse is refused (rerun ``--make-reference``).

It writes the diagram (``--png PATH``, default ``impact_precision.png`` in the working folder; the shipped one is
``docs/validation/impact/impact_precision.png``), prints one line per setting, then
``fastest_within_1e-3: SETTING T s`` (the fastest of :func:`mjjoint.impact.run.run_impact`'s integrators within 1e-3
of range over the whole window that also stays within 1e-3 of RK4 at 5e-6 s under 0.8 and 1.2 times the pulse,
:func:`robust`, each of its checks printed; its wall time) and last ``impact_wall_s: T``, the wall time of a run
at the impact's default setting (:data:`mjjoint.impact.run.DEFAULT_SETTING`), measured in the same process. Wall
times on a shared machine are noisy: compare them within one run.

Run: ``python benchmarks/impact_precision.py [--make-reference] [--png PATH]``.
"""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
import time
import warnings
from pathlib import Path

import mujoco
import numpy as np
from matplotlib.figure import Figure

from mjjoint.check.impact import column_floors, compare_impact, head_neck_description, reference_impact
from mjjoint.engine.dynamic import INTEGRATORS as RUN_INTEGRATORS
from mjjoint.engine.scene import Scene
from mjjoint.impact.pulse import Pulse, read_pulse
from mjjoint.impact.report import NBDL_PULSE
from mjjoint.impact.run import DEFAULT_SETTING, RangeWarning, run_impact, setting_name
from mjjoint.resources import data_path, scene_path

HERE = Path(__file__).resolve().parent
REFERENCE_CSV = HERE / "impact_reference_nbdl.csv"
FINGERPRINT = HERE / "impact_reference_nbdl.json"
INTEGRATORS = ("RK4", "Euler", "implicitfast", "implicit", "discrete")
"""MuJoCo 4.2's integrators (``mjtIntegrator``). ``implicit`` and ``discrete`` (the velocity-stepping integrator added
in MuJoCo 3.14, which folds the constraint rows' springs into the solve; its ``qacc`` is the step map) are not
options of :func:`mjjoint.impact.run.run_impact`: this benchmark adds them to its table of integrators
(:data:`mjjoint.engine.dynamic.INTEGRATORS`) for the diagram only."""
EXTRA_INTEGRATORS = {"implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT, "discrete": mujoco.mjtIntegrator.mjINT_DISCRETE}
TIMESTEPS = (5e-6, 1e-5, 1.25e-5, 1.4e-5, 1.45e-5, 1.5e-5, 2e-5, 5e-5, 1e-4, 2e-4)
BOUNDED = "RK4 bounded"
"""The diagram's name of RK4 with a step that follows its stability bound (:mod:`mjjoint.impact.step_bound`)."""
SAFETY = 0.8
"""The bounded runs' fraction of the stability bound."""
CAPS = (2.5e-5, 4e-5, 6e-5, 1e-4, 2e-4)
"""The bounded runs' largest steps [s] (RK4's truncation error where the bound is far)."""
VALID_WINDOW_S = 0.080
"""The ``valid`` window's end [s]: the NBDL run's validity horizon (docs/VALIDATION.md §7)."""
ACCURACY = 1e-3
AMPLITUDES = (0.8, 1.2)
"""The pulse's scales at which the fastest setting must stay within :data:`ACCURACY` too (:func:`robust`)."""
RETIMES = 2
"""Further interleaved runs of each setting within :data:`ACCURACY`, the least CPU time of all its runs ranking it
(one run's time on a shared machine varies by half with the neighbours' load)."""
FINEST = 5e-6
"""The RK4 step the scaled pulses' runs are judged against [s]."""


def fingerprint(scene: Scene, pulse_path: Path) -> dict[str, str]:
    """SHA-256 of the head–neck description the engine simulates and of the pulse file."""
    description = json.dumps(head_neck_description(scene.model), sort_keys=True, default=float)
    return {"description_sha256": hashlib.sha256(description.encode()).hexdigest(),
            "pulse_sha256": hashlib.sha256(pulse_path.read_bytes()).hexdigest()}


def make_reference() -> None:
    """Compute the reference over the whole pulse and cache it with its provenance (module docstring)."""
    scene, pulse_path = Scene(str(scene_path("head_neck.xml"))), data_path(NBDL_PULSE)
    done = {"rows": 0}

    def progress(rows: int) -> None:
        if rows - done["rows"] >= 30:
            done["rows"] = rows
            print(f"reference: {rows} rows", file=sys.stderr, flush=True)

    history = reference_impact(head_neck_description(scene.model), pulse_path, progress=progress)
    if history.failure is not None:
        raise SystemExit(f"the reference failed: {history.failure}")
    history.write_csv(REFERENCE_CSV, "(assets/head_neck.xml's export)")
    commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=HERE, capture_output=True, text=True).stdout.strip()
    FINGERPRINT.write_text(json.dumps({
        **fingerprint(scene, pulse_path), "scene": "assets/head_neck.xml", "pulse": f"mjjoint/data/{NBDL_PULSE}",
        "method": history.method, "rtol": history.rtol, "rows": int(history.columns["t"].size),
        "wall_s": history.wall_s, "commit": commit,
        "command": "python benchmarks/impact_precision.py --make-reference"}, indent=1) + "\n")
    print(f"wrote {REFERENCE_CSV} ({history.columns['t'].size} rows, {history.wall_s:.0f} s)")


def read_reference(scene: Scene, pulse_path: Path) -> dict[str, np.ndarray]:
    """The cached reference's columns, refused where its fingerprint is not this scene's and pulse's."""
    if not REFERENCE_CSV.exists():
        raise SystemExit(f"no cached reference {REFERENCE_CSV}: run with --make-reference first")
    stored = json.loads(FINGERPRINT.read_text())
    now = fingerprint(scene, pulse_path)
    stale = [k for k, v in now.items() if stored.get(k) != v]
    if stale:
        raise SystemExit(f"the cached reference belongs to another scene or pulse ({', '.join(stale)} differ): "
                         "rerun with --make-reference")
    lines = [ln for ln in REFERENCE_CSV.read_text().splitlines() if ln and not ln.startswith("#")]
    table = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]])
    return {name: table[:, i] for i, name in enumerate(lines[0].split(","))}


def worst(engine: dict[str, np.ndarray], reference: dict[str, np.ndarray], floors: dict[str, float],
          until: float | None = None) -> tuple[float, str]:
    """The largest relative deviation over every common column (and its column), over the rows to ``until``."""
    n = min(engine["t"].size, reference["t"].size)
    if until is not None:
        n = min(n, int(np.searchsorted(reference["t"], until * (1 + 1e-12), side="right")))
    cut = {k: v[:n] for k, v in engine.items()}
    ref = {k: v[:n] for k, v in reference.items()}
    w = compare_impact(cut, ref, ACCURACY, floors)["worst"]
    return float(w["relative"]), str(w["column"])


def measure(scene_file: str, pulse, integrator: str, timestep: float, safety: float | None = None):
    """One whole run (static start, steps, outputs), its wall time and its CPU time (what the machine's load changes
    less); ``safety``: the step follows RK4's stability bound, at most ``timestep``."""
    scene = Scene(scene_file)
    start, cpu = time.perf_counter(), time.process_time()
    result = run_impact(scene, pulse, timestep=timestep, integrator=integrator, step_safety=safety)
    return result, time.perf_counter() - start, time.process_time() - cpu


def robust(scene_file: str, pulse, floors: dict[str, float], integrator: str, timestep: float,
           safety: float | None = None) -> bool:
    """Whether ``integrator`` at ``timestep`` stays within :data:`ACCURACY` of RK4 at :data:`FINEST` (converged:
    within 4e-5 of the reference under the mean pulse) at each of :data:`AMPLITUDES` times the pulse, over the whole
    run, printing each deviation: a default's stated accuracy is claimed for other pulses than the one measured."""
    ok = True
    for a in AMPLITUDES:
        scaled = Pulse(pulse.t, pulse.ax * a, pulse.az * a, pulse.theta * a)
        fine = run_impact(Scene(scene_file), scaled, timestep=FINEST)
        result = run_impact(Scene(scene_file), scaled, timestep=timestep, integrator=integrator, step_safety=safety)
        dev, column = (float("inf"), "diverged") if result.diverged else worst(result.columns, fine.columns, floors)
        print(f"{setting_name(integrator, timestep, safety)} at {a:g} x the pulse, against RK4 {FINEST:g} s: "
              f"{dev:.3g} ({column}; {result.steps} steps)", flush=True)
        ok = ok and dev <= ACCURACY
    return ok


def diagram(rows: list[dict], path: Path) -> None:
    """Deviation (whole window, valid window dashed) against wall time per integrator; written whole or not at all."""
    fig = Figure(figsize=(8, 5.5), layout="constrained")
    ax = fig.subplots()
    for k, integrator in enumerate((*INTEGRATORS, BOUNDED)):
        mine = [r for r in rows if r["label"] == integrator]
        whole = [r for r in mine if np.isfinite(r["whole"])]
        valid = [r for r in mine if np.isfinite(r["valid"])]
        named = f"RK4 <= cap at {SAFETY:g} x its stability bound" if integrator == BOUNDED else integrator
        ax.loglog([r["cpu_s"] for r in whole], [r["whole"] for r in whole], "o-", color=f"C{k}",
                  label=f"{named}, 0-299 ms")
        ax.loglog([r["cpu_s"] for r in valid], [r["valid"] for r in valid], "s--", color=f"C{k}", alpha=0.6, ms=4,
                  label=f"{named}, 0-{VALID_WINDOW_S * 1e3:.0f} ms (valid)")
        for r in whole:
            ax.annotate(f"{r['timestep']:g}", (r["cpu_s"], r["whole"]), fontsize=7, xytext=(3, 3),
                        textcoords="offset points")
    ax.axhline(ACCURACY, color="k", lw=0.8, ls=":")
    ax.text(ax.get_xlim()[0], ACCURACY, " 1e-3 of range", va="bottom", fontsize=8)
    ax.set_xlabel("CPU time of the whole run [s] (static start, steps, rows; one process)")
    ax.set_ylabel("largest |engine - reference| / range, over every column")
    ax.set_title("NBDL 15 g impact, head_neck.xml: work-precision (labels: time step [s], bounded: its cap; a run "
                 "that diverges has no 0-299 ms point)", fontsize=9)
    ax.legend(fontsize=7)
    tmp = path.with_name(path.stem + ".tmp.png")
    fig.savefig(tmp, dpi=110)
    tmp.replace(path)


RUN_OPTIONS = tuple(RUN_INTEGRATORS)
"""The integrators :func:`mjjoint.impact.run.run_impact` offers (the default is chosen among them)."""


def main() -> None:
    for name, value in EXTRA_INTEGRATORS.items():
        RUN_INTEGRATORS.setdefault(name, value)  # for the diagram only (INTEGRATORS)
    if "--make-reference" in sys.argv:
        make_reference()
        return
    png = Path(sys.argv[sys.argv.index("--png") + 1]) if "--png" in sys.argv else Path("impact_precision.png")
    scene_file, pulse_path = str(scene_path("head_neck.xml")), data_path(NBDL_PULSE)
    scene = Scene(scene_file)
    reference = read_reference(scene, pulse_path)
    floors = column_floors(head_neck_description(scene.model)["head"])
    pulse = read_pulse(pulse_path)
    rows = []
    print(f"{'setting':48s} {'wall_s':>7s} {'cpu_s':>6s} {'cpu us/step':>11s} {'dev 0-299 ms':>13s} {'(column)':14s} "
          f"{'dev 0-80 ms':>12s} {'(column)':14s} {'steps':>6s}")
    plan = [(i, dt, None, i) for i in INTEGRATORS for dt in TIMESTEPS] + [("RK4", cap, SAFETY, BOUNDED) for cap in CAPS]
    for integrator, dt, safety, label in plan:
        result, wall, cpu = measure(scene_file, pulse, integrator, dt, safety)
        whole, col = float("inf"), f"diverged {result.stopped_at * 1e3:.1f} ms" if result.diverged else ""
        valid, vcol = whole, col
        if not result.diverged:
            whole, col = worst(result.columns, reference, floors)
        if not result.diverged or result.stopped_at > VALID_WINDOW_S:  # the valid window's rows are all there
            valid, vcol = worst(result.columns, reference, floors, VALID_WINDOW_S)
        rows.append({"integrator": integrator, "timestep": dt, "safety": safety, "label": label, "wall_s": wall,
                     "cpu_s": cpu, "whole": whole, "valid": valid, "steps": result.steps})
        print(f"{setting_name(integrator, dt, safety):48s} {wall:7.2f} {cpu:6.2f} "
              f"{cpu / result.steps * 1e6:11.1f} {whole:13.3g} {col:14s} {valid:12.3g} {vcol:14s} "
              f"{result.steps:6d}", flush=True)
    within = [r for r in rows if r["whole"] <= ACCURACY and r["integrator"] in RUN_OPTIONS]
    for _ in range(RETIMES):  # interleaved: a change of the machine's load meets every candidate alike
        for r in within:
            r["cpu_s"] = min(r["cpu_s"], measure(scene_file, pulse, r["integrator"], r["timestep"], r["safety"])[2])
    within.sort(key=lambda r: r["cpu_s"])  # CPU time: the wall time of a shared machine is its load's
    print("the settings within 1e-3, by the least CPU time of " + f"{RETIMES + 1} runs: " + ", ".join(
        f"{setting_name(r['integrator'], r['timestep'], r['safety'])} {r['cpu_s']:.2f} s" for r in within))
    diagram(rows, png)
    print(f"wrote {png}", file=sys.stderr)
    best = next(r for r in within if robust(scene_file, pulse, floors, r["integrator"], r["timestep"], r["safety"]))
    print(f"fastest_within_1e-3: {setting_name(best['integrator'], best['timestep'], best['safety'])} "
          f"{best['wall_s']:.2f} s (CPU "
          f"{best['cpu_s']:.2f} s; among run_impact's integrators {', '.join(RUN_OPTIONS)}, within 1e-3 at "
          f"{' and '.join(f'{a:g}' for a in AMPLITUDES)} times the pulse too)")
    _, wall, _ = measure(scene_file, pulse, DEFAULT_SETTING.integrator, DEFAULT_SETTING.timestep,
                         DEFAULT_SETTING.safety)
    print(f"default setting {DEFAULT_SETTING.name}: stated accuracy {DEFAULT_SETTING.accuracy:.3g} of range")
    print(f"impact_wall_s: {wall:.2f}")


if __name__ == "__main__":
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RangeWarning)  # the same range warnings on every run: not the point here
        main()
