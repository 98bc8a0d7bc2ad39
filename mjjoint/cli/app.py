"""The ``mjjoint`` command line: one sub-command per job, each in its own module.

Exit status of every command: :class:`mjjoint.errors.ExitCode` (0 success; 1 a cross-check or
bound failed; 2 bad input or usage; 3 a solver did not converge, what was computed is still written);
130 interrupted (Ctrl-C: one line, and no partial output: :mod:`mjjoint.output.files`).
"""

from __future__ import annotations

import argparse
import importlib
import os
import re
import signal
import sys
import threading
import warnings

import mujoco

from mjjoint import __version__
from mjjoint.cli.commands import COMMANDS
from mjjoint.errors import ExitCode, MjjointError, exit_code_of
from mjjoint.output.files import INTERRUPT
from mjjoint_reference.errors import ReferenceError_


def _command_of(argv: list[str]) -> str | None:
    """The sub-command named in ``argv`` (its first word that is not an option), or None."""
    return next((word for word in argv if not word.startswith("-")), None)


class _Parser(argparse.ArgumentParser):
    """argparse's parser (each sub-command's too: ``add_subparsers`` makes them of the parser's class), reading every
    negative number after an option as its value: ``--timestep -1e-5`` as it reads ``--timestep -1``.

    argparse takes an argument that starts with ``-`` for a value only where its ``_negative_number_matcher`` finds a
    number (and no option of the parser looks like one); up to Python 3.13 that pattern knows ``-1`` and ``-0.5`` but
    not ``-1e-5``, which then reads as an unknown option: "expected one argument" instead of the option's own range
    message.
    """

    NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = self.NEGATIVE_NUMBER


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The parser of every sub-command (``command`` None), or of ``command`` alone (``""``: of none) with the
    others' summaries.

    Each sub-command's module (:data:`mjjoint.cli.commands.COMMANDS`; ``add_parser(subparsers)`` and
    ``run(args) -> int``) is imported only when its parser is built: ``mjjoint --help`` and ``mjjoint
    --version`` load none of them, ``mjjoint run ...`` only :mod:`mjjoint.cli.run`; a word that names no
    command gets argparse's "invalid choice" with the list.
    """
    parser = _Parser(
        prog="mjjoint",
        description="Eddy's (1977) nonlinear C7–T1 joint: MuJoCo engine and independent reference solver.")
    parser.add_argument("--version", action="version", version=f"mjjoint {__version__} (mujoco "
                        f"{mujoco.__version__}; mjjoint doctor for the details)")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    chosen = COMMANDS.get(command, ("",))[0]
    for name, (module, text) in COMMANDS.items():
        if name in sub.choices:
            continue  # added by the module of an earlier name (sweep adds sweep-report)
        if command is None or module == chosen:
            importlib.import_module(f"mjjoint.cli.{module}").add_parser(sub)
        else:
            sub.add_parser(name, help=text, add_help=False)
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


def _no_command(parser: argparse.ArgumentParser) -> int:
    """What ``mjjoint`` without a command does: print the usage and every command with its one-line summary
    (:data:`mjjoint.cli.commands.COMMANDS`) on stderr; exit status 2 (a usage error)."""
    width = max(map(len, COMMANDS))
    print(parser.format_usage(), "commands:", *(f"  {name:<{width}}  {text}" for name, (_, text) in COMMANDS.items()),
          "", "'mjjoint COMMAND --help' gives a command's options; 'mjjoint --help' this list with the options of "
          "mjjoint itself.", "mjjoint: error: no command given", sep="\n", file=sys.stderr)
    return ExitCode.INPUT


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``mjjoint`` script; without a command, the list of commands (:func:`_no_command`)."""
    argv = sys.argv[1:] if argv is None else argv
    INTERRUPT.clear()
    handler = signal.getsignal(signal.SIGINT)
    owner = threading.current_thread() is threading.main_thread()  # only the main thread may set a handler
    if owner:
        signal.signal(signal.SIGINT, _on_interrupt)
    unraisable, sys.unraisablehook = sys.unraisablehook, _unraisable(sys.unraisablehook)
    try:
        parser = build_parser(_command_of(argv) or "")
        if _command_of(argv) is None and not {"-h", "--help", "--version"} & set(argv):
            return _no_command(parser)
        args = parser.parse_args(argv)
        with _MujocoWarnings():
            code = _run(args)
        if not INTERRUPT.is_set():
            return code
    except KeyboardInterrupt:  # every output is written through a temporary file or folder: none is partial
        pass
    finally:
        sys.unraisablehook = unraisable
        if owner:
            signal.signal(signal.SIGINT, handler)
    print("mjjoint: interrupted: nothing partial was written", file=sys.stderr)
    return INTERRUPTED


def _on_interrupt(signum: int, frame: object) -> None:
    """SIGINT: recorded (:data:`mjjoint.output.files.INTERRUPT`: a swallowed one still stops the publishing), then
    Python's :class:`KeyboardInterrupt`."""
    INTERRUPT.set()
    raise KeyboardInterrupt


def _unraisable(hook):
    """``sys.unraisablehook`` for a run: the interrupt's :class:`KeyboardInterrupt`, raised where Python can only
    ignore it (a garbage collector's callback runs when the signal arrives), is not printed as a traceback but raised
    again, as the signal once more, so that the run still stops there (:func:`_on_interrupt`). Everything else goes
    to ``hook``."""
    def handle(report) -> None:
        if isinstance(report.exc_value, KeyboardInterrupt) and INTERRUPT.is_set():
            signal.raise_signal(signal.SIGINT)
        else:
            hook(report)
    return handle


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
