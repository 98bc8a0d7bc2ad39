"""The ``mjjoint`` command line: one sub-command per job, each in its own module.

Exit status of every command: :class:`mjjoint.errors.ExitCode` (0 success; 1 a cross-check or
bound failed; 2 bad input or usage; 3 a solver did not converge, what was computed is still written);
130 interrupted (Ctrl-C: one line, and no partial output: :mod:`mjjoint.output.files`).
"""

from __future__ import annotations

import argparse
import os
import sys
import warnings

import mujoco

from mjjoint import __version__
from mjjoint.cli import (
    chain,
    compare,
    export,
    fit,
    impact,
    ligament,
    paper_study,
    paper_tables,
    reference,
    run,
    scene,
    sweep,
    validate,
    view,
)
from mjjoint.errors import ExitCode, MjjointError, exit_code_of
from mjjoint_reference import ReferenceError_

#: Sub-command modules; each has ``add_parser(subparsers)`` and ``run(args) -> int``.
COMMANDS = [run, compare, scene, export, reference, paper_tables, paper_study, ligament, fit, chain, sweep,
            validate, impact, view]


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


class _MujocoWarnings:
    """MuJoCo's own warnings during a command: each printed once on stderr, none written to ``MUJOCO_LOG.TXT``.

    MuJoCo's default handler appends every warning to ``MUJOCO_LOG.TXT`` in the working directory; a
    user handler (``mujoco.set_mju_user_warning``) replaces that. The command's own messages state what a
    warning means (a diverged dynamic run is exit status 3 with its cause).
    """

    def __init__(self) -> None:
        self.seen: set[str] = set()

    def __call__(self, message: str) -> None:
        text = " ".join(str(message).split())
        if text not in self.seen:
            self.seen.add(text)
            print(f"mjjoint: MuJoCo warning: {text}", file=sys.stderr)

    def __enter__(self) -> _MujocoWarnings:
        self.previous = mujoco.get_mju_user_warning()
        mujoco.set_mju_user_warning(self)
        return self

    def __exit__(self, *exc) -> None:
        mujoco.set_mju_user_warning(self.previous)


INTERRUPTED = 130
"""The exit status of a command stopped by Ctrl-C (SIGINT), as a shell reports 128 + 2."""


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``mjjoint`` script."""
    try:
        args = build_parser().parse_args(argv)
        with _MujocoWarnings():
            return _run(args)
    except KeyboardInterrupt:  # every output is written through a temporary file or folder: none is partial
        print("mjjoint: interrupted: nothing partial was written", file=sys.stderr)
        return INTERRUPTED


def _run(args: argparse.Namespace) -> int:
    """Run the parsed command with the command line's error handling and warning format."""
    shown, warnings.showwarning = warnings.showwarning, _show_warning
    try:
        return int(args.func(args))
    except (ReferenceError_, MjjointError) as exc:
        code = exit_code_of(exc)
        print(f"mjjoint: {exc}" if code is ExitCode.NO_CONVERGENCE else f"mjjoint: error: {exc}", file=sys.stderr)
        return code
    except FileNotFoundError as exc:
        print(f"mjjoint: error: {exc}", file=sys.stderr)
        return ExitCode.INPUT
    except BrokenPipeError:  # the reader went away (e.g. `| head`): stop quietly, not a mismatch
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return ExitCode.OK
    finally:
        warnings.showwarning = shown


if __name__ == "__main__":
    sys.exit(main())
