"""``mjjoint segment-test MODEL [--level L ...] [--moments 1,1.5,2,3.5] [--preload 50] [--direction D] [--json]
[--out DIR]``: the pure-moment segment protocol on a joint or on levels of a chain (docs/VALIDATION.md §3).

Each level (a single joint, or a level of a chain description cut out with its two vertebrae, elements and facets
as the chain builds it: :mod:`mjjoint.validation.levels`) is run by the reference and by the engine on the same
rows; the table gives every point's rotation, its role (fitted, prediction, no data) and the level's specimen
data where the package has them. Exit status 0 when every point was computed and the engine agrees with the
reference within :data:`ENGINE_BOUND`; 1 when it does not; 3 when the solver stopped before a moment; 2 for bad
input (naming the file or option).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from mjjoint.cli.commands import summary as command_summary
from mjjoint.errors import ExitCode, InputError
from mjjoint.output.files import check_output_folder, write_text_atomic
from mjjoint.validation.data import DIRECTIONS
from mjjoint.validation.levels import DEFAULT_MOMENTS, STEP_NM, run_level, subjects, summary
from mjjoint.validation.segment import MAX_MOMENT_NM, PRELOAD_N

ENGINE_BOUND = 1e-6
"""Largest accepted engine-vs-reference deviation of a point's rotation, relative to the direction's range."""


def add_parser(sub) -> None:
    p = sub.add_parser("segment-test", help=command_summary("segment-test"),
                       description="Pure flexion/extension moments under an axial compressive preload, "
                                   "quasi-static, velocity term off, by the reference and the engine, on a joint "
                                   "(JSON or scene) or on levels of a chain description, each cut out with its two "
                                   "vertebrae, elements and facets. Prints the moment-rotation table with each "
                                   "point's role and the level's specimen data. Exit 0 when every point is computed "
                                   f"and the engine agrees with the reference within {ENGINE_BOUND:g}; 1 when it "
                                   "does not; 3 when a moment was not reached; 2 for bad input.")
    p.add_argument("model", type=Path, help="joint JSON, single-joint scene, or chain description JSON")
    p.add_argument("--level", action="append", metavar="L",
                   help="level to test (e.g. C4-C5; repeat for several; default every level)")
    p.add_argument("--moments", default=",".join(f"{m:g}" for m in DEFAULT_MOMENTS),
                   help="comma-separated moments [N m] to report, each > 0 (default %(default)s)")
    p.add_argument("--preload", type=str, default=f"{PRELOAD_N:g}",
                   help="axial compressive preload [N], >= 0 (default %(default)s)")
    p.add_argument("--direction", choices=("flexion", "extension", "both"), default="both",
                   help="the sign of the moments: flexion, extension or both (default %(default)s; "
                        "--moments are magnitudes)")
    p.add_argument("--json", action="store_true", help="print the JSON result instead of the table")
    p.add_argument("--out", type=Path, help="folder for segment_test.json, table.txt and one figure per level")
    p.set_defaults(func=run)


def parse_moments(text: str) -> tuple[float, ...]:
    """The ``--moments`` list: finite numbers > 0, at most a hundred times the protocol's largest moment."""
    cells = [c.strip() for c in text.split(",")]
    if not cells or any(not c for c in cells):
        raise InputError("--moments", "comma-separated numbers > 0 [N m], e.g. 1,1.5,2,3.5", text)
    out = []
    for c in cells:
        try:
            v = float(c)
        except ValueError:
            raise InputError("--moments", "numbers > 0 [N m]; this entry is not a number", c) from None
        if not math.isfinite(v) or v <= 0.0 or v > 100 * MAX_MOMENT_NM:
            raise InputError("--moments", f"finite moments > 0 and <= {100 * MAX_MOMENT_NM:g} N m "
                             "(a magnitude: --direction gives the sign)", c)
        out.append(v)
    return tuple(dict.fromkeys(out))


def parse_preload(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise InputError("--preload", "a number >= 0 [N] (axial compression)", text) from None
    if not math.isfinite(v) or v < 0.0:
        raise InputError("--preload", "a finite number >= 0 [N] (axial compression)", text)
    return v


def protocol(moments, preload: float, directions) -> dict:
    return {"preload_N": preload, "moments_Nm": list(moments), "directions": list(directions),
            "steps": f"0 to {max(moments):g} N m in {STEP_NM:g} N m steps, the reported moments added",
            "description": (f"pure moment under {preload:g} N axial compression (F23 = -{preload:g} N held), "
                            "quasi-static, velocity term off; rotation = |gamma - gamma(neutral)|; the reference "
                            "(full Newton) and the engine (MuJoCo, quasi-static) on the same rows; a point is "
                            "judged where at least 3 specimens of the level reach its moment"),
            "engine_bound": ENGINE_BOUND}


def table(model: str, results, points) -> str:
    from mjjoint.validation.report import relabel_steps

    def f(v, p=4):
        return "-" if v is None else f"{v:.{p}g}"

    lines = [f"mjjoint segment-test: {model}",
             f"{'level':<7} {'direction':<9} {'M [N m]':>7} {'rot [deg]':>9} {'role':<10} {'n':>2} {'low':>7} "
             f"{'high':>7} {'mean':>7} {'sd':>6} {'z':>6} {'judged':<8} {'eng-ref':>8}"]
    for p in points:
        judged = "-" if p["role"] == "no data" else (
            "not computed" if p["rotation_deg"] is None else ("inside" if p.get("inside") else "OUTSIDE"))
        lines.append(f"{p['level']:<7} {p['direction']:<9} {p['moment_Nm']:>7g} {f(p['rotation_deg']):>9} "
                     f"{p['role']:<10} {p['n']:>2} {f(p.get('low')):>7} {f(p.get('high')):>7} "
                     f"{f(p.get('mean')):>7} {f(p.get('sd'), 3):>6} {f(p.get('z'), 2):>6} {judged:<8} "
                     f"{f(p['engine_vs_reference'], 2):>8}{'  facets pull' if p['facet_tension'] else ''}")
    s = summary(points)
    mz = "-" if s["predictions_mean_abs_z"] is None else f"{s['predictions_mean_abs_z']:.2f}"
    lines.append(f"{s['inside']} of {s['judged']} judged points inside the specimens' range; predictions: "
                 f"{s['predictions_inside']} of {s['predictions']} inside, mean |z| {mz}")
    if any(p["role"] == "unknown" for p in points):
        lines.append("note: role 'unknown': a chain scene carries no calibration records; run the description JSON "
                     "to see which points are fitted and which are predictions")
    for r in results:
        for d, run in r.runs.items():
            if run.failure:
                lines.append(f"note: {r.subject.level} {d}: the reference stopped: {relabel_steps(run, run.failure)}")
            if d in r.engine_failures:
                lines.append(f"note: {r.subject.level} {d}: no engine comparison: {r.engine_failures[d]}")
    return "\n".join(lines)


def figures(out: Path, model: str, results, curves) -> None:
    """One PNG per level: the model's moment-rotation curves over the level's specimens."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from mjjoint.validation.levels import data_level
    from mjjoint.validation.report import save_figure

    for r in results:
        fig, axes = plt.subplots(1, len(r.runs), figsize=(5.2 * len(r.runs), 4), squeeze=False)
        for ax, (d, run) in zip(axes[0], r.runs.items(), strict=True):
            spec = [c for c in curves if c.level == data_level(r.subject.level) and c.direction == d]
            for c in spec:
                ax.plot(c.moment, c.rotation, color="0.75", lw=1)
            ax.plot(run.moment[:run.rotation.size], run.rotation, "tab:red", lw=2, label="model (reference)")
            if d in r.engine:
                e = r.engine[d]
                ax.plot(run.moment[:e.rotation.size], e.rotation, "k:", lw=1.5, label="model (engine)")
            for p in r.points:
                if p["direction"] == d and p["role"] != "no data":
                    ax.vlines(p["moment_Nm"], p["low"], p["high"], colors="tab:green", lw=6, alpha=0.35)
                    ax.errorbar(p["moment_Nm"], p["mean"], yerr=p["sd"], fmt="none", ecolor="k", capsize=4)
            ax.plot([], [], color="0.75", label=f"{r.subject.level} specimens ({len(spec)}, Nightingale)"
                    if spec else "no specimen data at this level")
            ax.plot([], [], color="tab:green", lw=6, alpha=0.35, label="specimen range (n >= 3)")
            ax.set(xlabel="moment [N m]", ylabel=f"{d} rotation [deg]", xlim=(0, max(run.moment)),
                   title=f"{model}: {r.subject.level} {d}")
            ax.legend(fontsize=7)
        save_figure(fig, out / f"segment_{r.subject.level}.png")
        plt.close(fig)


def run(args: argparse.Namespace) -> int:
    moments = parse_moments(args.moments)
    preload = parse_preload(args.preload)
    if not args.model.is_file():
        raise InputError("MODEL", "an existing joint JSON, scene or chain description", str(args.model))
    if args.out is not None:
        check_output_folder(args.out, "--out")
    directions = DIRECTIONS if args.direction == "both" else (args.direction,)
    _, found = subjects(args.model, args.level)
    from mjjoint.validation.data import load_segment_curves

    curves = load_segment_curves()
    results = []
    for s in found:
        results.append(run_level(s, moments, preload, directions, curves))
        if not args.json:
            print(f"mjjoint: segment test of {s.level} done", file=sys.stderr)
    points = [p for r in results for p in r.points]
    doc = {"model": args.model.name, "protocol": protocol(moments, preload, directions), "results": points,
           "summary": summary(points),
           "engine_failures": [{"level": r.subject.level, "direction": d, "reason": why}
                               for r in results for d, why in r.engine_failures.items()]}
    text = json.dumps(doc, indent=1, allow_nan=False) + "\n"
    report = table(args.model.name, results, points)
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        write_text_atomic(args.out / "segment_test.json", text)
        write_text_atomic(args.out / "table.txt", report + "\n")
        figures(args.out, args.model.name, results, curves)
    sys.stdout.write(text if args.json else report + "\n")
    if any(p["rotation_deg"] is None for p in points):
        return ExitCode.NO_CONVERGENCE
    if any(p["engine_vs_reference"] is None or p["engine_vs_reference"] > ENGINE_BOUND for p in points):
        return ExitCode.MISMATCH
    return ExitCode.OK
