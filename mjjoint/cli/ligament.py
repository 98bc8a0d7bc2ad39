"""``mjjoint ligament-test``: simulate Chapter III tensile tests (one test, several, or a specimen's series).

Each test's pulse (Δe, Δt) comes from Appendix C; its constants from ``--constants``,
else from Table 4.1 for the four fitted tests, else the printed average of the
specimen's ligament (Table 3.1 → Table 4.1, MODEL.md §10); a test that goes beyond the
deflection or rate those constants were fitted on (:func:`mjjoint.law.constants.tested_range`,
e.g. test 179's Δe = 0.1 in against 0–0.05 in) is warned about on stderr. The velocity
term is the project's ``dissipative`` form by default, equal to the paper's A5·x·ẋ on
these pulses (x ≥ 0). Every option is checked before anything is printed or written;
``--samples`` must give at least :data:`~mjjoint.ligament.records.MIN_SAMPLES` samples
per test, the fewest ``mjjoint fit`` accepts. ``--engine mujoco`` runs
the test in the MuJoCo test machine (:mod:`mjjoint.ligament.machine`) and checks it
against the law module (exit status 1 beyond 1e-9 relative). Writes the records as CSV
(``test,t,x,F`` and, with ``--xdot``, the exact velocity) and a load–deflection PNG.

``--failure-law LIGAMENT[:LEVEL]`` tests the fitted law through failure of a ligament and level of
``failure_laws.json`` (MODEL.md §18; default level C7-T1) instead: a displacement history that pulls it past
failure, unloads it, reloads it and unloads it again (:func:`mjjoint.ligament.machine.failure_pulls`, in
``--duration`` seconds, the strain rate over ``--gauge-length``), with the damage carried from sample to sample; with
``--engine mujoco`` in the test machine, checked against the law module. Its record is test 0.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from mjjoint import units as _units
from mjjoint.cli.commands import summary
from mjjoint.cli.options import UNIT_CHOICES
from mjjoint.errors import ExitCode, InputError
from mjjoint.law.constants import TABLE_4_1, ligament_constants, tested_range
from mjjoint.law.failure import FailureLaw
from mjjoint.law.tissue import DEFAULT_FORM, TissueLaw
from mjjoint.ligament.machine import TestMachine, failure_forces, failure_pulls, law_deviation, machine_record
from mjjoint.ligament.plots import plot_loops
from mjjoint.ligament.records import MIN_SAMPLES, Record, convert_record, write_records
from mjjoint.ligament.tensile import AppendixCTest, Pulse, add_noise, appendix_c, pulse_of, series, simulate
from mjjoint.output.files import check_output_file
from mjjoint.resources import data_path
from mjjoint.validation.failure_laws import LAWS_FILE

__all__ = ["MACHINE_TOLERANCE", "add_parser", "run"]

MACHINE_TOLERANCE = 1e-9
"""Bound on the MuJoCo machine's relative deviation from the law module (DESIGN.md §5)."""
_RANGE_SLACK = 1e-9
"""Relative margin on the tested range, so that a rate computed as 0.07/0.07 in/s is not 'beyond 1 in/s'."""


def add_parser(sub) -> None:
    p = sub.add_parser("ligament-test", help=summary("ligament-test"),
                       description="Simulate triangular-pulse tensile tests of a ligament with Eq 2.1 "
                                   "(the hysteresis loops of Fig. 4.1) and write test,t,x,F records and a "
                                   "load-deflection PNG.")
    p.add_argument("tests", nargs="*", type=int, metavar="TEST",
                   help="Appendix C test numbers (default: the Table 4.1 tests 184 185 173 175)")
    p.add_argument("--specimen", help="every test of a specimen (Appendix C series), e.g. 17X")
    p.add_argument("--constants", nargs=5, type=float, metavar=("A1", "A2", "A3", "A4", "A5"),
                   help="Eq 2.1 constants in lb-in-s for every test (default: Table 4.1 per test, "
                        "else the ligament's average)")
    p.add_argument("--form", choices=("dissipative", "x_xdot"), default=DEFAULT_FORM,
                   help="velocity term: A5·max(x,0)·ẋ (default, as every mjjoint command) or the paper's "
                        "A5·x·ẋ; identical on these pulses, whose deflection is never negative")
    p.add_argument("--rounding", type=float, default=0.0, metavar="RHO",
                   help="rounded apex: half-width as a fraction of the rise time (default 0, sharp)")
    p.add_argument("--samples", type=int, default=401,
                   help=f"samples per test, at least {MIN_SAMPLES} (default 401)")
    p.add_argument("--noise", type=float, default=0.0, metavar="FRACTION",
                   help="Gaussian load noise, fraction of the peak load (e.g. 0.01)")
    p.add_argument("--seed", type=int, default=0, help="seed of the noise (default 0)")
    p.add_argument("--xdot", action="store_true", help="write the exact velocity as column xdot")
    p.add_argument("--engine", choices=("law", "mujoco"), default="law",
                   help="load from the law module or from the MuJoCo test machine")
    p.add_argument("--units", choices=tuple(UNIT_CHOICES), default="lb-in-s",
                   help="units of the CSV (default lb-in-s)")
    p.add_argument("--failure-law", metavar="LIGAMENT[:LEVEL]",
                   help="instead of Appendix C tests: pull the fitted law through failure of this ligament and level "
                        "(failure_laws.json, e.g. posterior_longitudinal:C7-T1) past failure, unload and reload it")
    p.add_argument("--duration", type=float, default=1.0, metavar="S",
                   help="--failure-law: the history's duration in s (default 1)")
    p.add_argument("--gauge-length", type=float, default=0.02, metavar="M",
                   help="--failure-law: the specimen's length at zero deflection in m, for its strain rate "
                        "(default 0.02)")
    p.add_argument("--out", type=Path, required=True, metavar="CSV", help="records to write")
    p.add_argument("--png", type=Path, help="load-deflection figure (default: CSV name with .png)")
    p.set_defaults(func=run)


def _tests(args: argparse.Namespace) -> list[int]:
    tests = list(args.tests)
    if args.specimen:
        tests += [t.test for t in series(args.specimen)]
    return tests or list(TABLE_4_1)


def _law(test: int, args: argparse.Namespace) -> TissueLaw:
    if args.constants is not None:
        constants = tuple(args.constants)
    elif test in TABLE_4_1:
        constants = TABLE_4_1[test].constants
    else:
        ligament = appendix_c()[test].ligament
        if not ligament:
            raise InputError("--constants", f"constants for test {test} (its ligament is unknown)")
        constants = ligament_constants(ligament)
    return TissueLaw(constants, form=args.form, name=f"test {test}")


def _check_options(args: argparse.Namespace) -> None:
    """The options that no test checks by itself (the pulse checks ``--rounding``)."""
    if args.samples < MIN_SAMPLES:
        raise InputError("--samples", f"at least {MIN_SAMPLES} samples per test (the fewest mjjoint fit accepts)",
                         args.samples)
    if not (math.isfinite(args.noise) and args.noise >= 0.0):
        raise InputError("--noise", "a non-negative fraction of the peak load", args.noise)


def _range_warning(row: AppendixCTest, pulse: Pulse, record: Record) -> str | None:
    """Why a test goes beyond the range its ligament's constants were fitted on, or None."""
    rng = tested_range(row.ligament)
    x_hi = float(record.x.max())
    beyond = []
    if x_hi > rng.x_hi * (1.0 + _RANGE_SLACK):
        beyond.append(f"peak deflection {x_hi:g} in (tested {rng.x_lo:g}–{rng.x_hi:g} in)")
    if pulse.rate > rng.v_max * (1.0 + _RANGE_SLACK):
        beyond.append(f"rate {pulse.rate:g} in/s (tested ≤ {rng.v_max:g} in/s)")
    if not beyond:
        return None
    return (f"test {row.test} ({row.ligament}) goes beyond the range its {row.ligament} constants were fitted on "
            f"({rng.source}): {', '.join(beyond)}; its loads there extrapolate Eq 2.1")


def _failure_law(args: argparse.Namespace) -> FailureLaw:
    """The fitted law named by ``--failure-law`` (its history's options checked)."""
    if args.tests or args.specimen or args.constants is not None:
        raise InputError("--failure-law", "no Appendix C tests, --specimen or --constants beside it",
                         args.failure_law)
    for option, value in (("--duration", args.duration), ("--gauge-length", args.gauge_length)):
        if not (math.isfinite(value) and value > 0.0):
            raise InputError(option, "a positive number", value)
    ligament, _, level = args.failure_law.partition(":")
    level = level or "C7-T1"
    path = data_path(LAWS_FILE)
    laws = json.loads(path.read_text(encoding="utf-8"))["laws"]
    if ligament not in laws:
        raise InputError("--failure-law", f"a ligament of {LAWS_FILE}: {', '.join(laws)}", args.failure_law)
    if level not in laws[ligament]:
        raise InputError("--failure-law", f"a level of {ligament}: {', '.join(laws[ligament])}", args.failure_law)
    return FailureLaw.from_fields(laws[ligament][level], f"laws.{ligament}.{level}.", str(path))


def _run_failure(args: argparse.Namespace, units: str) -> int:
    """``--failure-law``: the pulls through failure, by the law module or in the MuJoCo machine (module docstring)."""
    law = _failure_law(args)
    t, x, v = failure_pulls(law, args.duration, max(args.samples, MIN_SAMPLES))
    expected = failure_forces(law, x, v, args.gauge_length)
    status = ExitCode.OK
    line = (f"{args.failure_law}: pulled to {max(x) * 1e3:.4g} mm ({max(x) / law.failure_deflection:g} x_f), "
            f"peak load {max(expected):.4g} N, after failure at most {float(law.damage(max(x))[0]):.4g} of it")
    force = expected
    if args.engine == "mujoco":
        force, _ = TestMachine(law, args.gauge_length).load(x, v)
        dev = float(max(abs(force - expected)) / max(abs(expected)))
        ok = dev <= MACHINE_TOLERANCE
        status = status if ok else ExitCode.MISMATCH
        line += f"; MuJoCo vs law {dev:.2e} of the peak ({'ok' if ok else 'FAIL'} ≤ {MACHINE_TOLERANCE:g})"
    print(line)
    record = convert_record(Record(0, t, x, force, v), _units.SI, units)
    write_records([record], args.out, xdot=args.xdot, units_stated=units)
    png = args.png or args.out.with_suffix(".png")
    plot_loops([record], png, units=units, title="Load vs. deflection (law through failure, MODEL.md §18)")
    print(f"wrote {args.out} and {png}")
    return status


def run(args: argparse.Namespace) -> int:
    units = UNIT_CHOICES[args.units]
    _check_options(args)
    if args.failure_law is not None:
        check_output_file(args.out, "--out")
        check_output_file(args.png or args.out.with_suffix(".png"), "--png")
        return _run_failure(args, units)
    check_output_file(args.out, "--out")
    check_output_file(args.png or args.out.with_suffix(".png"), "--png")
    plan: list[tuple[Pulse, AppendixCTest, TissueLaw]] = [
        (pulse_of(test, args.rounding), appendix_c()[test], _law(test, args)) for test in _tests(args)]
    status = ExitCode.OK
    records = []
    for pulse, row, law in plan:
        rec = simulate(law, pulse, samples=args.samples, test=row.test)
        warning = _range_warning(row, pulse, rec) if args.constants is None and row.ligament else None
        if warning:
            print(f"mjjoint: warning: {warning}", file=sys.stderr)
        line = (f"test {row.test} ({row.ligament or '?'}, {row.specimen}): Δe = {row.peak_extension:g} in, "
                f"Δt = {row.rise_time * 1e3:g} ms ({row.rate:g} in/s); pre-stress {row.prestress:g} lb, "
                f"A1 = {law.constants[0]:g} lb; peak load {rec.F.max():.4g} lb")
        if args.engine == "mujoco":
            rec = machine_record(law, rec, gauge_length=row.initial_set)
            dev = law_deviation(law, rec)
            ok = dev <= MACHINE_TOLERANCE
            status = status if ok else ExitCode.MISMATCH
            line += f"; MuJoCo vs law {dev:.2e} relative ({'ok' if ok else 'FAIL'} ≤ {MACHINE_TOLERANCE:g})"
        print(line)
        records.append(convert_record(add_noise(rec, args.noise, args.seed + row.test), _units.US, units))
    write_records(records, args.out, xdot=args.xdot, units_stated=units)
    png = args.png or args.out.with_suffix(".png")
    plot_loops(records, png, units=units, title="Load vs. deflection (Eq 2.1, Fig. 4.1)")
    print(f"wrote {args.out} and {png}")
    return status
