"""Command-line options shared by several commands: the physics overrides and the unit systems."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from mjjoint import units
from mjjoint.errors import InputError
from mjjoint.resources import shipped_file

__all__ = ["MAX_TIMESTEP", "UNIT_CHOICES", "add_physics_options", "check_duration", "input_file", "notice",
           "physics_overrides", "timestep"]

#: The longest MuJoCo time step any command accepts [s] (the stiffest element modes need far less).
MAX_TIMESTEP = 1e-3

#: Unit-system names a user may give on the command line (``--units``), and the system each names: the names the
#: files use (``# units: lb-in-s``, ``"units": "N-m-s"``), and ``SI`` for N-m-s.
UNIT_CHOICES = {"lb-in-s": units.US, "N-m-s": units.SI, "SI": units.SI}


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


def notice(reading: units.Reading) -> None:
    """Print the notice of the units rule (:func:`mjjoint.units.read_in`) on stderr, if it has one."""
    if reading.notice:
        print(f"mjjoint: note: {reading.notice}", file=sys.stderr)


def timestep(text: str) -> float:
    """``--timestep`` of every command (an argparse ``type``): a positive number of seconds, at most
    :data:`MAX_TIMESTEP`; anything else is a usage error (exit 2) before any work."""
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not 0.0 < value <= MAX_TIMESTEP:
        raise argparse.ArgumentTypeError(f"expected a number of seconds in (0, 1e-3], got {text!r}")
    return value


def check_duration(duration: float | None, pulse_times, pulse: str) -> None:
    """``--duration`` of every command that runs a pulse: None (the whole pulse) or a time [s] from the pulse's
    second row (a run records the rows up to it: one row is no history) to its end."""
    if duration is None:
        return
    second, end = float(pulse_times[1]), float(pulse_times[-1])
    if not second <= duration <= end:
        raise InputError("--duration", f"a time in [{second:g}, {end:g}] s (from the second row of the pulse {pulse} "
                         f"to its end at {end * 1e3:g} ms)", duration)


def input_file(text: str) -> Path:
    """An input file named on the command line (an argparse ``type``).

    A path that exists is the user's file; a folder is refused ("is a directory", exit 2); a name that does not exist
    here but names a file mjjoint ships (``c7t1_physiological.json``, ``assets/head_neck.xml``,
    ``mjjoint/data/loads_ramp.csv``: :func:`mjjoint.resources.shipped_file`) is that file, wherever the user stands;
    any other name is passed on as given (the command says that no such file exists).
    """
    path = Path(text)
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{text} is a directory, not a file")
    if path.exists():
        return path
    return shipped_file(text) or path
