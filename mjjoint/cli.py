"""The ``mjjoint`` command line: one sub-command per job, each in its own module.

Exit status of every command: 0 success; 1 a cross-check or bound failed; 2 bad input or
usage; 3 a solver did not converge (what was computed is still written).
"""

from __future__ import annotations

import argparse
import os
import sys
import warnings

from mjjoint_reference import ReferenceError_

from . import (
    __version__,
    chain_command,
    compare_command,
    export_command,
    fit_command,
    ligament_command,
    paper_study,
    paper_tables,
    reference_command,
    run_command,
    sweep_command,
    validate_command,
)
from .errors import MjjointError

EXIT_OK, EXIT_MISMATCH, EXIT_INPUT, EXIT_NO_CONVERGENCE = 0, 1, 2, 3

#: Sub-command modules; each has ``add_parser(subparsers)`` and ``run(args) -> int``.
COMMANDS = [run_command, compare_command, export_command, reference_command, paper_tables, paper_study,
            ligament_command, fit_command, chain_command, sweep_command, validate_command]


def add_physics_options(parser: argparse.ArgumentParser, *, engine: bool = False) -> None:
    """Options that override the joint's physics settings (shared by the solver commands).

    The engine (``engine=True``) has exact trigonometry and the implicit velocity only,
    and no ``xdot`` diagnostic form.
    """
    parser.add_argument("--element-model", choices=("component", "axial"),
                        help="the paper's component model (eq 2.14) or the axial (tendon) model")
    forms = ("dissipative", "x_xdot") if engine else ("dissipative", "x_xdot", "xdot")
    parser.add_argument("--velocity-form", choices=forms,
                        help="velocity term of Eq 2.1: A5·max(x,0)·ẋ (the default), the paper's A5·x·ẋ"
                             + ("" if engine else ", or A5·ẋ (diagnostic)"))
    parser.add_argument("--no-velocity", action="store_true", help="drop the velocity term (A5 := 0)")
    parser.add_argument("--slack", action=argparse.BooleanOptionalAction, default=None,
                        help="tension-only ligaments and compression-only disc (MODEL.md §5)")
    if not engine:
        parser.add_argument("--trig", choices=("exact", "small_angle"), help="trigonometry of the C7 map")
        parser.add_argument("--scheme", choices=("implicit", "lagged"),
                            help="velocity from the implicit backward difference (default), or lagged one step "
                                 "(explicit: it needs dt > 2c/k, about 3 ms on the default joint, and diverges at "
                                 "the shipped 2 ms; MODEL.md §9)")


def physics_overrides(args: argparse.Namespace) -> dict:
    """The physics options given on the command line, as ``Joint.with_options`` keywords."""
    out = {}
    for option, key in (("element_model", "element_model"), ("trig", "trig"),
                        ("velocity_form", "velocity_form"), ("scheme", "velocity_scheme")):
        if getattr(args, option, None):
            out[key] = getattr(args, option)
    if args.no_velocity:
        out["velocity_enabled"] = False
    if args.slack is not None:
        out["slack"] = args.slack
    return out


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="mjjoint",
        description="Eddy's (1977) nonlinear C7–T1 joint: MuJoCo engine and independent reference solver.")
    parser.add_argument("--version", action="version", version=f"mjjoint {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module in COMMANDS:
        module.add_parser(sub)
    return parser


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """Warnings on the command line: one line each, without the source line."""
    print(f"mjjoint: warning: {message}", file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``mjjoint`` script."""
    args = build_parser().parse_args(argv)
    shown, warnings.showwarning = warnings.showwarning, _show_warning
    try:
        return args.func(args)
    except (ReferenceError_, MjjointError) as exc:
        if getattr(exc, "step", None) is not None:
            print(f"mjjoint: {exc}", file=sys.stderr)
            return EXIT_NO_CONVERGENCE
        print(f"mjjoint: error: {exc}", file=sys.stderr)
        return EXIT_INPUT
    except FileNotFoundError as exc:
        print(f"mjjoint: error: {exc}", file=sys.stderr)
        return EXIT_INPUT
    except BrokenPipeError:  # the reader went away (e.g. `| head`): stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_MISMATCH
    finally:
        warnings.showwarning = shown


if __name__ == "__main__":
    sys.exit(main())
