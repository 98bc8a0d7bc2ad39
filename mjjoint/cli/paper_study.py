"""``mjjoint paper-study``: Eddy's Chapter V on the default joint, figures and the claims checked
(the study itself: :mod:`mjjoint.paper.study`)."""

from __future__ import annotations

import argparse
import importlib.util
import sys
from pathlib import Path

from mjjoint.cli.commands import summary
from mjjoint.cli.options import UNIT_CHOICES, input_file, notice
from mjjoint.errors import ExitCode
from mjjoint.model.loads import read_loads
from mjjoint.output.files import check_output_folder, write_text_atomic
from mjjoint.output.progress import progress_bar
from mjjoint.paper.study import (
    CASES,
    EARLY,
    LATE,
    LENGTH_UNITS,
    claims,
    claims_text,
    figures,
    hazard_notes,
    in_units,
    window_text,
)
from mjjoint.resources import DEFAULT_JOINT, DEFAULT_JOINT_M35, LOADS_RAMP, data_path
from mjjoint_reference import Loads, load_joint, solve_history


def add_parser(sub) -> None:
    """Register ``paper-study`` on the CLI's sub-parsers (``argparse`` ``add_subparsers`` object)."""
    p = sub.add_parser("paper-study", help=summary("paper-study"),
                       description="Run Eddy's Chapter V study with the reference solver (component model; "
                                   "alpha -22 and -35 deg, velocity term on and off; the paper's x*xdot form on "
                                   "-22 deg for reference), write Figs 5.1-5.6 and claims.md, which states from "
                                   "the computed numbers whether each claim of sections 5.2-5.3 holds.")
    p.add_argument("--out", type=Path, default=Path("paper_study"), help="output folder (default paper_study)")
    p.add_argument("--loads", type=input_file, default=None,
                   help="loads CSV (stated units are converted; none stated: read in lb-in-s, the joint's), "
                        f"spanning at least {LATE[1] * 1e3:.0f} ms "
                        f"(default the shipped {LOADS_RAMP})")
    p.add_argument("--units", choices=tuple(UNIT_CHOICES), default="lb-in-s",
                   help="units of the figures and claims.md (default lb-in-s, the paper's, to set beside its "
                        "figures; SI: those of mjjoint run's figures)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the study into ``args.out`` with the loads ``args.loads`` (None: the shipped ramp).

    Returns
    -------
    int
        The CLI's exit status: 0 done; 2 matplotlib missing or loads that do not span the
        paper's windows; 3 a run did not converge (the figures are written, the claims not).
    """

    if importlib.util.find_spec("matplotlib") is None:
        print("mjjoint: error: paper-study draws its figures with matplotlib: pip install 'mjjoint[figures]'",
              file=sys.stderr)
        return ExitCode.INPUT
    check_output_folder(Path(args.out), "--out")
    loads_path = Path(args.loads) if args.loads is not None else data_path(LOADS_RAMP)
    joints = {name: load_joint(data_path(name)) for name in (DEFAULT_JOINT, DEFAULT_JOINT_M35)}
    units = joints[DEFAULT_JOINT].units
    table, reading = read_loads(loads_path, units, used_by="the default joint's units")
    notice(reading)
    loads = Loads.from_arrays(*table.T, units=units, source=str(loads_path))
    if loads.t[0] > EARLY[0] or loads.t[-1] < LATE[1]:
        print(f"mjjoint: error: {loads_path}: the loads must span {window_text((EARLY[0], LATE[1]))} (the paper's "
              f"windows), got {loads.t[0] * 1e3:g}–{loads.t[-1] * 1e3:g} ms", file=sys.stderr)
        return ExitCode.INPUT
    shown = UNIT_CHOICES[getattr(args, "units", "lb-in-s")]
    runs, failures = {}, []
    out = Path(args.out)
    writers = figures(runs, out, shown)
    with progress_bar(len(CASES) + len(writers), "paper-study") as done:
        for k, case in enumerate(CASES, start=1):
            history = solve_history(joints[case.joint_file].with_options(**case.options), loads, "full")
            runs[case.key] = in_units(history.columns, units, shown)
            if history.failure is not None:
                failures.append(f"{case.label}: {history.failure}")
            done(k)
        for k, write in enumerate(writers, start=len(CASES) + 1):
            write()
            done(k)
    print(f"wrote Figs 5.1-5.6 to {out}/")
    if failures:
        for line in failures:
            print(f"mjjoint: reference solver: {line}", file=sys.stderr)
        print("mjjoint: claims not judged: a run did not converge (the figures show what was computed)",
              file=sys.stderr)
        return ExitCode.NO_CONVERGENCE
    text = claims_text(claims(runs, LENGTH_UNITS[shown]), loads_path, hazard_notes(runs, shown))
    write_text_atomic(out / "claims.md", text)
    print(text)
    print(f"wrote {out / 'claims.md'}")
    return ExitCode.OK
