"""``mjjoint compare SCENE.xml``: engine and reference on one model and history, DESIGN.md §5's table."""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import warnings
from pathlib import Path

import mujoco

from mjjoint import units as unit_conversion
from mjjoint.check.compare import AGAINST, DYNAMIC_REFERENCE_REFINEMENT, Comparison, compare
from mjjoint.check.notes import summary_line
from mjjoint.check.table import format_table
from mjjoint.cli.commands import summary
from mjjoint.cli.options import add_physics_options, input_file, notice, physics_overrides, timestep
from mjjoint.engine.dynamic import DEFAULT_INTEGRATOR, DEFAULT_TIMESTEP, INTEGRATORS
from mjjoint.engine.quasistatic import HazardWarning
from mjjoint.errors import ExitCode, InputError
from mjjoint.law.tissue import StaticForceError
from mjjoint.model.joint import parse_joint
from mjjoint.model.loads import read_chain_loads, read_loads, row0_error, static_force_reason
from mjjoint.output.progress import progress_bar
from mjjoint.scene.chain import parse_chain
from mjjoint.scene.configure import Options
from mjjoint.scene.export import export_chain, export_joint
from mjjoint.scene.load import load_model
from mjjoint.scene.params import chain_levels

EXIT_STATUSES = ("Exit status 0 when every bound holds, 1 when one is exceeded, 2 for bad input, 3 when a solver "
                 "did not converge or the dynamic run diverged.")
"""The exit statuses of ``compare`` and ``run`` (:func:`exit_status`), as their ``--help`` states them."""


def add_engine_arguments(p: argparse.ArgumentParser, *, scene_optional: bool) -> None:
    """Scene, loads, mode, facet and physics options (shared by ``compare`` and ``run``)."""

    if scene_optional:
        p.add_argument("scene", nargs="?", type=input_file, help="MJCF scene (default: the C7-T1 scene)")
    else:
        p.add_argument("scene", type=input_file, help="MJCF scene of an mjjoint joint")
    p.add_argument("--loads", type=input_file, help="loads CSV t,F13,F23,M3 (default: the shipped ramp)")
    p.add_argument("--mode", choices=("quasistatic", "dynamic"), default="quasistatic",
                   help="an equilibrium per load step, or mj_step with C7's mass (default quasistatic)")
    p.add_argument("--facet", choices=("equality", "contact"), default="equality",
                   help="bilateral facet constraint like the paper's, or unilateral contact")
    p.add_argument("--timestep", type=timestep, default=None, metavar="S",
                   help=f"MuJoCo time step of --mode dynamic [s] (default {DEFAULT_TIMESTEP:g}; lighter vertebrae "
                        "need a shorter one: the elements' forces are explicit)")
    p.add_argument("--integrator", choices=tuple(INTEGRATORS), default=None,
                   help=f"MuJoCo integrator of --mode dynamic (default {DEFAULT_INTEGRATOR}: the loads are applied at "
                        "every stage; Euler and implicitfast converge only at first order in the time step)")
    p.add_argument("--against", choices=AGAINST, default=None,
                   help="what --mode dynamic is judged against: the dynamic reference with every moving vertebra's "
                        "mass and inertia (default; bounds 1e-4 of range, 1e-3 on polynomial facets) or the massless "
                        "quasi-static reference (bound 1e-2: the vertebrae's inertia rings about it)")
    add_physics_options(p, engine=True)
    p.add_argument("--verbose", action="store_true",
                   help="print every range warning (value, limit, first time, steps), not one summary line")


def add_parser(sub) -> None:
    p = sub.add_parser("compare", help=summary("compare"),
                       description="Run the MuJoCo engine and the independent reference solver on the same "
                                   "model (the joint exported from the compiled scene) and load history, and "
                                   "print the deviation of gamma, x23, x32, F8 and every element force with "
                                   "the bound that applies. " + EXIT_STATUSES)
    add_engine_arguments(p, scene_optional=False)
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    p.set_defaults(func=run)


def scene_options(model: mujoco.MjModel, args: argparse.Namespace) -> Options:
    """The scene's own physics options (a chain's: chain-wide) with the command line's overrides."""

    own = Options.of(parse_joint(export_joint(model))) if chain_levels(model) is None else \
        parse_chain(export_chain(model)).options
    return dataclasses.replace(own, **physics_overrides(args))


def run_comparison(args: argparse.Namespace, scene: Path) -> Comparison:
    """Engine and reference on ``scene`` (a joint or a chain) with the options of ``args``."""
    for flag, value in (("--timestep", args.timestep), ("--integrator", args.integrator),
                        ("--against", args.against)):
        if value is not None and args.mode != "dynamic":
            raise InputError(flag, "to be given only with --mode dynamic (a quasi-static run has no time step, "
                             "integrator or dynamic reference)", value)
    model = load_model(scene)
    options = scene_options(model, args)
    if chain_levels(model) is None:
        table, reading = read_loads(args.loads, unit_conversion.SI)
    else:
        table, reading = read_chain_loads(args.loads, export_chain(model))
    notice(reading)
    dynamic_reference = args.mode == "dynamic" and args.against != "quasistatic"
    refine = DYNAMIC_REFERENCE_REFINEMENT if args.mode == "dynamic" and not dynamic_reference else 1
    steps = len(table) if dynamic_reference else (len(table) - 1) * refine + 1
    try:
        with (progress_bar(len(table), f"engine ({args.mode})") as done,
              progress_bar(steps, "dynamic reference" if dynamic_reference else "reference") as reference_done,
              warnings.catch_warnings()):
            warnings.simplefilter("ignore", HazardWarning)  # the table states the hazard
            result = compare(str(scene), table, mode=args.mode, facet=args.facet, options=options,
                             timestep=args.timestep or DEFAULT_TIMESTEP,
                             integrator=args.integrator or DEFAULT_INTEGRATOR, against=args.against, progress=done,
                             reference_progress=reference_done)
    except StaticForceError as exc:  # the loads' row 0 overloads an element in the section 5.1 state
        row0 = table[0, :4] if reading.units == reading.to_units else \
            unit_conversion.loads(table[:1, :4], reading.to_units, reading.units)[0]
        raise row0_error(args.loads, reading, row0, static_force_reason(exc)) from None
    print_notes(result.warnings, args.verbose)
    return result


def print_notes(notes, verbose: bool) -> None:
    """The range warnings on stderr: every line with ``--verbose``, else one summary line."""
    if verbose:
        for line in notes:
            print(f"mjjoint: warning: {line}", file=sys.stderr)
    elif notes:
        print(f"mjjoint: warning: {summary_line(notes)}", file=sys.stderr)


def exit_status(result: Comparison) -> ExitCode:
    """0 when every bound holds, 1 when one is exceeded, 3 when the dynamic run diverged (its cause on stderr)."""
    if result.settings.get("unstable"):
        last = float(result.engine["t"][-1]) if len(result.engine.get("t", ())) else float("nan")
        print(f"mjjoint: engine: the dynamic run diverged after t = {last:.4g} s (the rows computed so far are "
              f"kept): {result.settings.get('instability')}", file=sys.stderr)
        return ExitCode.NO_CONVERGENCE
    return ExitCode.OK if result.passed else ExitCode.MISMATCH


def run(args: argparse.Namespace) -> int:
    result = run_comparison(args, args.scene)
    if args.json:
        print(json.dumps(result.as_json(), indent=1))
    else:
        print(format_table(result))
    return exit_status(result)
