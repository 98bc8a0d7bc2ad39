"""``mjjoint sweep SPEC --out RESULTS`` and ``mjjoint sweep-report RESULTS``.

:func:`add_parser` adds both sub-commands and :func:`run` dispatches on ``args.command``, so the
module registers like the others (``COMMANDS`` in :mod:`mjjoint.cli.app`). Exit status: 0 success;
2 bad input; 3 some cases failed (they are recorded in the results with their errors).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from mjjoint.cli.commands import summary
from mjjoint.cli.extras import require_extra
from mjjoint.cli.options import input_file
from mjjoint.errors import ExitCode
from mjjoint.output.files import check_output_file, check_output_folder

__all__ = ["add_parser", "run"]


def _add_sweep(sub) -> None:
    p = sub.add_parser("sweep", help=summary("sweep"),
                       description="Run every case of a sweep description in parallel on the local cores (or on "
                                   "a running Dask cluster) into a Parquet file written incrementally; rerun the "
                                   "same command after an interruption to compute only the missing cases.")
    p.add_argument("spec", type=input_file, help="sweep description (.toml or .json, schema mjjoint-sweep/1)")
    p.add_argument("--out", type=Path, required=True, help="results file (Parquet) to write or resume")
    p.add_argument("--scheduler", metavar="ADDRESS", help="address of a running dask.distributed scheduler")
    p.add_argument("--workers", type=int, help="local worker processes (default: the number of cores)")
    p.set_defaults(func=run)


def _run_sweep(args: argparse.Namespace) -> int:
    require_extra("sweep", "sweep", ("pyarrow", "distributed") if args.scheduler else ("pyarrow",))
    from mjjoint.sweep.run import run_sweep
    from mjjoint.sweep.spec import load_spec

    if args.workers is not None and args.workers < 1:
        print(f"mjjoint: error: --workers must be >= 1, got {args.workers}", file=sys.stderr)
        return ExitCode.INPUT
    check_output_file(args.out, "--out")
    spec = load_spec(args.spec)
    for line in spec.notices:
        print(f"mjjoint: note: {line}", file=sys.stderr)
    done = run_sweep(spec, args.out, scheduler=args.scheduler, workers=args.workers)
    print(f"{spec.name}: {done.cases} cases ({done.computed} computed now, {done.cases - done.computed} found "
          f"done), {done.failed} failed; wrote {done.path}")
    return ExitCode.OK if done.failed == 0 else ExitCode.NO_CONVERGENCE


def _add_report(sub) -> None:
    p = sub.add_parser("sweep-report", help=summary("sweep-report"),
                       description="Write response plots (each output against each swept parameter), the local "
                                   "sensitivities at the base case (central finite differences of the sweep's own "
                                   "cases) and, for a Latin-hypercube sweep, the distribution of every output.")
    p.add_argument("results", type=input_file, help="results file of mjjoint sweep")
    p.add_argument("--out", type=Path, help="folder for the report (default: RESULTS without suffix + _report)")
    p.set_defaults(func=run)


def _run_report(args: argparse.Namespace) -> int:
    require_extra("sweep", "sweep-report", ("pyarrow",))
    from mjjoint.sweep.report import write_report

    out = args.out or args.results.with_name(args.results.stem + "_report")
    check_output_folder(out, "--out")
    written, text = write_report(args.results, out)
    print(text)
    print(f"wrote into {out}/: {', '.join(p.name for p in written)}")
    return ExitCode.OK



def add_parser(sub) -> None:
    """Add the ``sweep`` and ``sweep-report`` sub-commands."""
    _add_sweep(sub)
    _add_report(sub)


def run(args: argparse.Namespace) -> int:
    """Run the sub-command ``args.command`` (``sweep`` or ``sweep-report``)."""
    return _run_report(args) if args.command == "sweep-report" else _run_sweep(args)
