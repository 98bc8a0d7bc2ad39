"""``mjjoint reference JOINT.json LOADS.csv --out RESULT.csv``: run the independent solver.

``--dynamic --pulse PULSE.csv DESCRIPTION.json``: the dynamic reference of a head–neck chain (an ``eddy-chain/1``
description with a ``head``) with T1 driven by the pulse (:mod:`mjjoint_reference.head_neck.head_neck`, docs/CHAIN.md
§8.1); the result has the engine's impact columns. Vertebrae that state no mass properties get the literature values the
engine uses (:func:`mjjoint.check.impact.complete_masses`).

``--facet unilateral`` (or the joint's ``facet_contact``) solves with one-sided facets, contact lost where the
bilateral facet would pull and regained where the facets would overlap (quasi-static, velocity term off;
:mod:`mjjoint_reference.quasistatic.unilateral`); the result gains the column ``facet_open``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from mjjoint import units
from mjjoint.check.impact import complete_masses
from mjjoint.cli.commands import summary
from mjjoint.cli.compare import print_notes
from mjjoint.cli.options import add_physics_options, check_duration, input_file, notice, physics_overrides
from mjjoint.errors import ExitCode, InputError
from mjjoint.model.loads import read_loads, row0_error, static_force_reason
from mjjoint.output.files import check_output_file, write_text_atomic
from mjjoint.output.progress import progress_bar
from mjjoint.scene.facets import FACET_CONTACT
from mjjoint_reference import History, Loads, compare_histories, load_joint, solve_history
from mjjoint_reference import InputError as ReferenceInputError
from mjjoint_reference.dynamic.dynamic import DEFAULT_RTOL, solve_dynamic
from mjjoint_reference.dynamic.dynamic import METHODS as DYNAMIC_METHODS
from mjjoint_reference.formats.io import read_json
from mjjoint_reference.formats.pulse import read_pulse
from mjjoint_reference.head_neck.head_neck import parse_head_neck, solve_head_neck
from mjjoint_reference.joint.model import SolverModel


def add_parser(sub) -> None:

    p = sub.add_parser("reference", help=summary("reference"),
                       description="Quasi-static solution of the paper's 31 equations (and/or the reduced "
                                   "formulation) for a joint JSON and a loads CSV (MODEL.md §11); with --dynamic, "
                                   "C7's motion with its mass and inertia (MODEL.md §17).")
    p.add_argument("joint", type=input_file,
                   help="joint JSON (schema eddy-c7t1-joint/1); with --pulse a head-neck chain description "
                        "(eddy-chain/1 with a 'head')")
    p.add_argument("loads", type=input_file, nargs="?",
                   help="loads CSV: t,F13,F23,M3 (stated units are converted to the joint's; a file that states none "
                        "is read in the joint's units); not with --pulse")
    p.add_argument("--out", type=Path, required=True, help="result CSV to write")
    p.add_argument("--solver", choices=("full", "reduced", "both"), default="full",
                   help="full 31-unknown Newton solver, reduced formulation, or both cross-checked "
                        "(the reduced result goes to OUT with suffix .reduced.csv)")
    p.add_argument("--convergence-log", type=Path, metavar="JSON",
                   help="also write every step's convergence record (residual and step per iteration)")
    p.add_argument("--facet", choices=(*FACET_CONTACT.values(), *FACET_CONTACT),
                   help="facet constraint: bilateral, the paper's (F8 may pull), or unilateral, one-sided contact, "
                        "lost and regained (quasi-static: needs the velocity term off; --dynamic: either); "
                        "equality and contact, the names run, compare and impact use, are the same two; default: "
                        "the joint's facet_contact "
                        "(bilateral if absent)")
    p.add_argument("--tol", type=float, default=1e-9,
                   help="largest relative deviation allowed between full and reduced (default 1e-9)")
    p.add_argument("--dynamic", action="store_true",
                   help="integrate C7's Newton-Euler equations with its mass and inertia (the joint's 'inertial', "
                        "MODEL.md §11.1, §17) instead of the quasi-static steps; the result adds C7's velocities")
    p.add_argument("--method", choices=DYNAMIC_METHODS, default="Radau",
                   help="--dynamic: scipy's stiff integrator (default Radau)")
    p.add_argument("--rtol", type=float, default=DEFAULT_RTOL,
                   help=f"--dynamic: the integrator's relative tolerance (default {DEFAULT_RTOL:g})")
    p.add_argument("--pulse", type=input_file, metavar="PULSE.csv",
                   help="--dynamic on a head-neck description: T1 driven by this pulse (eddy-pulse/1, docs/CHAIN.md "
                        "§8), gravity on, from the static equilibrium with T1 held; the result has the columns of "
                        "'mjjoint impact'")
    p.add_argument("--duration", type=float, help="--pulse: stop after this time [s] (default: the pulse's end)")
    add_physics_options(p)
    p.add_argument("--verbose", action="store_true",
                   help="print every range warning (value, limit, first time, steps), not one summary line")
    p.set_defaults(func=run)


def _solve(joint, loads, solver: str, model: SolverModel) -> History:
    with progress_bar(len(loads), f"reference ({solver})") as bar:
        return solve_history(joint, loads, solver, model=model, progress=bar)


def run(args: argparse.Namespace) -> int:

    if not args.tol > 0.0:
        print(f"mjjoint: error: --tol must be > 0, got {args.tol}", file=sys.stderr)
        return ExitCode.INPUT
    check_output_file(args.out, "--out")
    if args.convergence_log is not None:
        check_output_file(args.convergence_log, "--convergence-log")
    if args.pulse is not None or args.duration is not None:
        return _run_head_neck(args)
    if args.loads is None:
        raise InputError("loads", "a loads CSV (t,F13,F23,M3), or --dynamic --pulse PULSE.csv for a head-neck "
                         "description", None)
    overrides = physics_overrides(args)
    facets = None if args.facet is None else FACET_CONTACT.get(args.facet, args.facet)
    if facets is not None and not args.dynamic:  # dynamic: solve_dynamic's facets, with the velocity term on or off
        overrides["facet_contact"] = facets
    joint = load_joint(args.joint).with_options(**overrides)
    if joint.facet_contact == "unilateral" and args.solver == "both":
        raise InputError("--solver", "full or reduced with unilateral facets (--solver both cross-checks the two "
                         "bilateral formulations; the unilateral solve has one)", args.solver)
    if joint.facet_contact == "unilateral" and joint.law_form != "off":
        raise InputError("--facet", "the velocity term off with unilateral facets (they are quasi-static only: "
                         "add --no-velocity)", "unilateral with the velocity term on", str(args.joint))
    table, reading = read_loads(args.loads, joint.units, used_by="the joint file's units")
    notice(reading)
    loads = Loads.from_arrays(*table.T, units=joint.units, source=str(args.loads))
    try:
        model = SolverModel(joint, loads.row(0))
    except ReferenceInputError as exc:  # the section 5.1 state cannot carry row 0
        row0 = units.loads(table[:1], joint.units, reading.units)[0] if reading.converts else table[0]
        raise row0_error(args.loads, reading, row0, static_force_reason(exc)) from None
    if args.dynamic:
        return _run_dynamic(args, joint, loads, model, facets)
    solvers = ("full", "reduced") if args.solver == "both" else (args.solver,)
    histories = {name: _solve(joint, loads, name, model) for name in solvers}
    outputs = {"full" if args.solver != "reduced" else "reduced": args.out}
    if args.solver == "both":
        outputs["reduced"] = args.out.with_suffix(".reduced.csv")
    status = ExitCode.OK
    for name, path in outputs.items():
        history = histories[name]
        history.write_csv(path)
        if args.convergence_log is not None and name == next(iter(outputs)):
            write_text_atomic(args.convergence_log, json.dumps(history.convergence_log(), indent=1) + "\n")
        done = sum(s.record.converged for s in history.steps)
        print(f"{history.solver}: {done}/{len(loads)} load steps converged; wrote {path}")
        if name == next(iter(outputs)):
            print_notes(history.warnings, args.verbose)
        if history.failure is not None:
            print(f"mjjoint: {name} solver: {history.failure}", file=sys.stderr)
            status = ExitCode.NO_CONVERGENCE
    if status == ExitCode.OK and args.solver == "both":
        deviation = compare_histories(histories["reduced"].columns, histories["full"].columns)
        worst = max(deviation, key=lambda c: deviation[c][1])
        rel = deviation[worst][1]
        verdict = "agree" if rel <= args.tol else "DISAGREE"
        print(f"full and reduced {verdict}: largest relative deviation {rel:.3e} ({worst}), tol {args.tol:g}")
        if rel > args.tol:
            status = ExitCode.MISMATCH
    return status


def _run_dynamic(args: argparse.Namespace, joint, loads, model: SolverModel, facets: str | None) -> int:
    """``--dynamic``: the dynamic reference's history, written like the quasi-static one (``facets``: ``--facet``,
    None for the joint's ``facet_contact``)."""
    if args.solver != "full":
        print("mjjoint: error: --solver: the dynamic reference has one formulation (give --solver only without "
              "--dynamic)", file=sys.stderr)
        return ExitCode.INPUT
    with progress_bar(len(loads), f"dynamic reference ({args.method})") as bar:
        try:
            history = solve_dynamic(joint, loads, method=args.method, rtol=args.rtol, model=model, progress=bar,
                                    facets=facets)
        except ReferenceInputError as exc:  # the loads' time column (a history too long to integrate) or the joint
            raise exc.in_file(str(args.loads if exc.field == "t" else args.joint)) from None
    history.write_csv(args.out)
    if args.convergence_log is not None:
        write_text_atomic(args.convergence_log, json.dumps(history.convergence_log(), indent=1) + "\n")
    steps = sum(r.steps for r in history.integrator)
    print(f"dynamic: {len(history.steps)}/{len(loads)} load rows reached in {steps} {args.method} steps "
          f"(rtol {args.rtol:g}); wrote {args.out}")
    return _dynamic_exit(history, args.verbose)


def _run_head_neck(args: argparse.Namespace) -> int:
    """``--dynamic --pulse``: the head-neck chain's dynamic reference under a T1 pulse."""
    if args.pulse is None:
        raise InputError("--duration", "only with --pulse", args.duration)
    if not args.dynamic:
        raise InputError("--pulse", "with --dynamic (the pulse drives the dynamic reference's T1)", str(args.pulse))
    if args.loads is not None:
        raise InputError("loads", "no loads CSV with --pulse (T1's motion and gravity load the chain)", str(args.loads))
    unused = [name for name, given in (("--solver", args.solver != "full"), ("--facet", args.facet is not None),
                                       ("--convergence-log", args.convergence_log is not None),
                                       ("physics options", bool(physics_overrides(args)))) if given]
    if unused:
        raise InputError(unused[0], "not with --pulse (the description states the head-neck chain's physics)",
                         unused[0])
    source = str(args.joint)
    try:
        description = complete_masses(read_json(source, "head-neck chain JSON"))
        head_neck = parse_head_neck(description)
        pulse = read_pulse(args.pulse)
    except ReferenceInputError as exc:
        raise exc.in_file(exc.source or source) from None
    except InputError as exc:
        raise InputError(exc.field, exc.allowed, exc.got, source) from None
    check_duration(args.duration, pulse.t, str(args.pulse))
    rows = len(pulse) if args.duration is None else int(np.searchsorted(pulse.t, args.duration, side="right"))
    with progress_bar(rows, f"dynamic reference, head-neck ({args.method})") as bar:
        history = solve_head_neck(head_neck, pulse, duration=args.duration, method=args.method, rtol=args.rtol,
                                  progress=bar)
    history.write_csv(args.out, source)
    c = history.columns
    i = int(np.argmax(np.abs(c["head_rot_deg"])))
    steps = sum(r.steps for r in history.integrator)
    print(f"dynamic reference (head-neck): {len(c['t'])}/{rows} pulse rows reached in {steps} {args.method} "
          f"steps (rtol {args.rtol:g}, {history.wall_s:.1f} s); head rotation peak {c['head_rot_deg'][i]:.2f} deg at "
          f"{c['t'][i] * 1e3:.1f} ms; wrote {args.out}")
    return _dynamic_exit(history, args.verbose)


def _dynamic_exit(history, verbose: bool) -> int:
    """A dynamic reference run's notes, its failure (if any) on stderr, and its exit status."""
    print_notes(history.warnings, verbose)
    if history.failure is not None:
        print(f"mjjoint: dynamic reference: {history.failure}", file=sys.stderr)
        return ExitCode.NO_CONVERGENCE
    return ExitCode.OK
