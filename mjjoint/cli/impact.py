"""``mjjoint impact SCENE --pulse PULSE.csv [--out DIR] [--json]``: the head–neck scene in a crash pulse;
``mjjoint impact DESCRIPTION.json --sweep SPEC.toml --out DIR``: an impact sweep (docs/SWEEP.md)."""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from mjjoint.check.compare import BOUNDS
from mjjoint.check.impact import (
    bound_for,
    column_floors,
    compare_impact,
    head_neck_description,
    overlay_figure,
    reference_impact,
    summary_entry,
)
from mjjoint.cli.commands import summary as command_summary
from mjjoint.cli.extras import require_extra
from mjjoint.cli.options import check_duration, input_file, timestep
from mjjoint.engine.scene import Scene
from mjjoint.errors import ExitCode, InputError
from mjjoint.impact.assumptions import scene_assumptions
from mjjoint.impact.pulse import implausible_pulse, read_pulse
from mjjoint.impact.ratings import volunteers_entry
from mjjoint.impact.report import (
    NBDL_PULSE,
    NBDL_SUBJECTS,
    OUTPUT_FILES,
    REFERENCE_FILES,
    VOLUNTEER_FILES,
    nbdl_subject,
    read_corridors,
    summary,
    valid_rows,
    write_outputs,
)
from mjjoint.impact.run import (
    DEFAULT_SETTING,
    DEFAULT_TIMESTEP,
    PRECISE_SETTING,
    SETTINGS,
    run_impact,
    setting_for,
)
from mjjoint.impact.volunteers import Volunteers, read_volunteers, severity_of_pulse
from mjjoint.output.files import check_output_folder, staged_folder
from mjjoint.output.progress import progress_bar
from mjjoint.resources import data_path
from mjjoint.scene.chain import load_chain
from mjjoint.scene.facets import FACET_CONTACT, FACET_MODES
from mjjoint.scene.load import load_model
from mjjoint.sweep.impact_spec import load_impact_sweep
from mjjoint_reference import InputError as ReferenceInputError
from mjjoint_reference.dynamic.dynamic import METHODS, check_integrator


def add_parser(sub) -> None:
    p = sub.add_parser("impact", help=command_summary("impact"),
                       description="Simulate a head-neck scene (mjjoint chain of a description with a 'head', e.g. "
                                   "assets/head_neck.xml) with T1 driven by a pulse CSV (eddy-pulse/1: t, ax, az, "
                                   "theta with a units line; docs/CHAIN.md §8), gravity on. Prints the validity "
                                   "horizon (where the model leaves its laws' rising branches, the failure forces or "
                                   "the levels' rotation limit) and, before it, the head's peak rotation, Nij, NIC "
                                   "and, for the shipped NBDL pulse, the comparison with the volunteers. Exit status "
                                   "0 when the run completed, 3 when it diverged (left physics: a non-finite value, a "
                                   "level past 90 deg, the head or C0-C2 past 180 deg, the head past 1000 g; the "
                                   "rows before are still written), 1 when --reference finds a column beyond its "
                                   "dynamic bound, 2 for bad input. A run ends at the pulse's last row (the "
                                   "shipped NBDL pulse: 299.0 ms) or at --duration.")
    p.add_argument("scene", type=input_file,
                   help="head-neck MJCF scene (with --sweep: its chain description JSON, e.g. assets/head_neck.json)")
    p.add_argument("--pulse", type=input_file, help=f"pulse CSV (default: the NBDL 15 g mean T1 pulse, "
                                                          f"mjjoint/data/{NBDL_PULSE}; the 8 g one: "
                                                          f"mjjoint/data/neck/nbdl_8g/pulse_t1_mean.csv)")
    p.add_argument("--out", type=Path, help=f"write {', '.join(OUTPUT_FILES)} here")
    p.add_argument("--json", action="store_true", help="print the JSON summary instead of the table")
    p.add_argument("--accuracy", type=float, metavar="FRACTION",
                   help=f"the fastest measured setting within this fraction of range of the dynamic reference "
                        f"({', '.join(f'{s.accuracy:g}: {s.name}' for s in SETTINGS)}; default "
                        f"{DEFAULT_SETTING.accuracy:g}; with --reference {PRECISE_SETTING.accuracy:g}, the "
                        f"cross-check's own; measured by benchmarks/impact_precision.py)")
    p.add_argument("--precise", action="store_true",
                   help=f"--accuracy {PRECISE_SETTING.accuracy:g}: {PRECISE_SETTING.name}")
    p.add_argument("--timestep", type=timestep,
                   help=f"MuJoCo time step [s] instead of a measured setting (with --integrator alone: "
                        f"{DEFAULT_TIMESTEP:g})")
    p.add_argument("--integrator", choices=("RK4", "Euler", "implicitfast"),
                   help="MuJoCo integrator instead of a measured setting (with --timestep alone: RK4)")
    p.add_argument("--duration", type=float, help="stop after this time [s] (default: the pulse's end)")
    p.add_argument("--facet", choices=FACET_MODES, default="equality",
                   help="facet contact of every level: equality (default: bilateral, the paper's; F8 < 0 is warned "
                        "where the facets would separate) or contact (unilateral: a facet opens instead of pulling, "
                        "F8 >= 0; openings reported; --reference then solves unilateral facets too)")
    p.add_argument("--no-corridors", action="store_true", help="do not compare with the NBDL volunteers")
    p.add_argument("--volunteers", type=Path, metavar="DIR",
                   help="compare every rated channel with the volunteers' folder DIR (channels/ and corridors/, "
                        "docs/VALIDATION.md §7; default: the shipped NBDL folder of a shipped NBDL pulse); writes "
                        "volunteers.png")
    p.add_argument("--rate", action="store_true",
                   help="ISO/TS 18571 rating of every channel against the volunteers and overall, over the results "
                        "(to the validity horizon) and over the volunteers' whole test (the extra mjjoint[ratings]; "
                        "some 15-30 s more)")
    p.add_argument("--verbose", action="store_true",
                   help="print every range warning (per element and level: first time, value, limit) instead of "
                        "one summary line")
    p.add_argument("--nbdl-subject", choices=NBDL_SUBJECTS, metavar="PID",
                   help=f"drive T1 with one NBDL volunteer's pulse and compare with their head rotation "
                        f"({', '.join(NBDL_SUBJECTS)})")
    p.add_argument("--sweep", type=input_file, metavar="SPEC",
                   help="run the impact sweep SPEC (eddy-impact-sweep/1, TOML or JSON: pulse amplitude, time scale, "
                        "tissue parameters; docs/SWEEP.md) on the chain description SCENE; writes "
                        "DIR/impact_sweep.parquet (one record per case)")
    p.add_argument("--workers", type=int, metavar="N",
                   help="--sweep: worker processes the chunks of cases are shared out to (default: the number of "
                        "cores; 1: in this process); the records do not depend on it")
    p.add_argument("--reference", action="store_true",
                   help="also run the independent dynamic reference (mjjoint_reference.head_neck.head_neck: Radau, "
                        "Newton-Euler with T1 prescribed; minutes for the NBDL pulse's 299 ms) on the scene's "
                        "description and the same pulse, and compare every column against the dynamic bound (exit 1 "
                        "when one is exceeded); with --out also reference.csv and reference.png (engine and reference "
                        "overlaid)")
    p.add_argument("--reference-rtol", type=float, metavar="RTOL",
                   help="--reference: the reference's relative tolerance (default 1e-10)")
    p.set_defaults(func=run)


def run_sweep(args: argparse.Namespace) -> int:
    """The ``--sweep`` form: chunks of cases on worker processes, one Parquet record each, a line per case printed."""
    require_extra("sweep", "impact --sweep", ("pyarrow",))
    from mjjoint.sweep.impact_run import run_impact_sweep  # pyarrow: the extra "sweep"

    if args.out is None:
        raise InputError("--out", "an output folder for impact_sweep.parquet", None)
    given = [name for name, set_ in (
        ("--pulse", args.pulse is not None), ("--nbdl-subject", args.nbdl_subject is not None),
        ("--duration", args.duration is not None), ("--timestep", args.timestep is not None),
        ("--integrator", args.integrator is not None), ("--accuracy", args.accuracy is not None),
        ("--precise", args.precise), ("--facet", args.facet != "equality"),
        ("--reference", args.reference), ("--reference-rtol", args.reference_rtol is not None)) if set_]
    if given:
        raise InputError("--sweep", "the pulse, duration, time step, integrator and facet mode in the sweep "
                         "description, not on the command line (and no --reference: the dynamic reference checks "
                         "one run, not a sweep)", "/".join(given))
    if args.scene.suffix.lower() != ".json":
        raise InputError("scene", "with --sweep, the chain description .json (e.g. assets/head_neck.json; the sweep "
                         "builds every case's scene from it), not an MJCF scene", str(args.scene))
    spec = load_impact_sweep(args.sweep)
    chain_obj = load_chain(args.scene)[1]
    if "head" not in chain_obj:
        raise InputError("head", "a head-neck chain description (with a 'head', docs/CHAIN.md §8)", "none",
                         source=str(args.scene))
    out = check_output_folder(args.out, "--out")
    out.mkdir(parents=True, exist_ok=True)
    path, records = run_impact_sweep(spec, chain_obj, out / "impact_sweep.parquet",
                                     workers=args.workers or os.cpu_count() or 1, progress=True)
    names = [p.name for p in spec.parameters]
    print("peaks before each case's validity horizon (valid_until_ms)")
    print("case  " + "  ".join(names) + "  head_rot_peak_deg  Nij  NIC  valid_until_ms  status")
    for r in records:
        values = "  ".join(f"{r[f'param.{n}']:g}" for n in names)
        if r["error"] is not None:
            print(f"{r['case_id']:4d}  {values}  failed: {r['error']}")
            continue
        status = f"DIVERGED at {r['stopped_at_s'] * 1e3:.1f} ms" if r["diverged"] else "ok"
        print(f"{r['case_id']:4d}  {values}  {r['out.head_rotation_peak_deg']:.2f}  {r['out.nij']:.3f}  "
              f"{r['out.nic_m2_s2']:.2f}  {r['out.valid_until_s'] * 1e3:.1f}  {status}")
    print(f"wrote {path}", file=sys.stderr)
    bad = any(r["error"] is not None or r["diverged"] for r in records)
    return ExitCode.NO_CONVERGENCE if bad else ExitCode.OK


def run(args: argparse.Namespace) -> int:
    if args.workers is not None and (args.sweep is None or args.workers < 1):
        raise InputError("--workers", "a whole number >= 1, with --sweep", args.workers)
    if args.sweep is not None:
        return run_sweep(args)
    if args.out is not None:
        check_output_folder(args.out, "--out")  # before the run: a place it cannot write must not cost the run
    if args.nbdl_subject is not None:
        if args.pulse is not None:
            raise InputError("--nbdl-subject", "either --pulse or --nbdl-subject", "both")
        pulse, t_measured, rot_measured = nbdl_subject(args.nbdl_subject)
        pulse_path, corridors = f"NBDL volunteer {args.nbdl_subject} (mjjoint/data/neck/nbdl_15g)", None
    else:
        pulse_path = args.pulse or data_path(NBDL_PULSE)
        pulse = read_pulse(pulse_path)
        for implausible in implausible_pulse(pulse):
            print(f"mjjoint: note: {implausible}", file=sys.stderr)
        severity = severity_of_pulse(pulse_path)
        corridors = read_corridors(severity) if severity is not None and not args.no_corridors else None
    volunteers = _volunteers(args, pulse_path if args.nbdl_subject is None else None)
    _check_reference_rtol(args)  # before the engine's run: a bad tolerance must not cost the run first
    check_duration(args.duration, pulse.t, str(pulse_path))
    integrator, timestep, safety = _setting(args)
    scene = _scene(args.scene, args.facet)
    with progress_bar(len(pulse.t), "impact") as done:
        result = run_impact(scene, pulse, timestep=timestep, integrator=integrator, duration=args.duration,
                            step_safety=safety, progress=done)
    subject = (args.nbdl_subject, t_measured, rot_measured) if args.nbdl_subject is not None else None
    info = summary(result, scene=str(args.scene), pulse=str(pulse_path), corridors=corridors,
                   assumptions=scene_assumptions(scene), subject=subject)
    if volunteers is not None:
        with progress_bar(1, "impact: ISO/TS 18571 ratings" if args.rate else "impact: volunteers") as done:
            info["volunteers"] = volunteers_entry(result.columns, valid_rows(result), volunteers, rate=args.rate)
            done(1)
    if args.verbose and result.validity is not None:
        for note in result.validity.notes:
            print(f"mjjoint: warning: {note}", file=sys.stderr)
    checked = _reference(args, scene, pulse if args.nbdl_subject is not None else pulse_path, result, info)
    if args.out is not None:
        extra = _reference_writers(result, *checked) if checked is not None else None
        # all or none; the files of an older run there that this one does not write go (mjjoint.output.files)
        files = len(OUTPUT_FILES) + len(extra or {}) + ("volunteers" in info)
        with (staged_folder(args.out, owned=(*OUTPUT_FILES, *REFERENCE_FILES, *VOLUNTEER_FILES)) as stage,
              progress_bar(files, "impact: writing the history, summary and figures") as done):
            written = write_outputs(result, stage, info, extra, progress=done)
        for path in written:
            print(f"wrote {args.out / path.name}", file=sys.stderr)
    if args.json:
        print(json.dumps(info, indent=1, default=float))
    else:
        _print_table(info, result)
        if checked is not None:
            _print_reference(info["reference"])
    if result.diverged or (checked is not None and checked[0].failure is not None):
        return ExitCode.NO_CONVERGENCE
    if checked is not None and not info["reference"]["pass"]:
        return ExitCode.MISMATCH
    return ExitCode.OK


def _fixed(value: float, digits: int) -> str:
    """``value`` with ``digits`` decimals, without a sign on a value that rounds to zero ("0.00", not "-0.00")."""
    text = f"{value:.{digits}f}"
    return text[1:] if text.startswith("-") and float(text) == 0.0 else text


def _angle(value: float) -> str:
    """A peak angle [deg] as printed: one decimal, or two significant digits where that would show 0.0 for a
    non-zero value (so the terminal never prints "0.0" where the JSON holds -0.00047)."""
    return _fixed(value, 1) if value == 0.0 or abs(value) >= 0.05 else f"{value:.2g}"


def _print_rotation(label: str, entry: dict, who: str, what: str) -> None:
    """One comparison of :func:`mjjoint.impact.report.rotation_against` (``who``: its key, ``what``: in words)."""
    end, peak = entry["at_window_end"], entry["peak_in_window"]
    whole = entry[f"{who}_whole_test_peak"]
    ratio = f"ratio_model_to_{who}"

    def shown(r: float | None) -> str:
        return "-" if r is None else f"{r:.2f}"

    print(f"{label}, over the same window 0-{entry['window_s'][1] * 1e3:.1f} ms: at {end['t_s'] * 1e3:.1f} ms model "
          f"{_fixed(end['model_deg'], 1)} deg, {what} {_fixed(end[f'{who}_deg'], 1)} deg (model/{what} "
          f"{shown(end[ratio])}); peaks in the window: model {_angle(peak['model_deg'])} deg at "
          f"{peak['model_time_s'] * 1e3:.1f} ms, {what} {_angle(peak[f'{who}_deg'])} deg at "
          f"{peak[f'{who}_time_s'] * 1e3:.1f} ms (model/{what} {shown(peak[ratio])}); {what}'s whole-test peak "
          f"{_angle(whole['deg'])} deg at {whole['time_s'] * 1e3:.1f} ms")


def _print_table(info: dict, result) -> None:
    """The terminal's summary: every figure as the JSON summary ``info`` holds it."""
    h, n = info["head"], info["nij"]
    print(f"simulated {info['settings']['simulated_s'] * 1e3:.1f} ms in {result.wall_s:.2f} s "
          f"({result.integrator}, dt {result.timestep:g} s)")
    if info["diverged"]:
        print(f"DIVERGED at {info['stopped_at_s'] * 1e3:.1f} ms ({info['stop_reason']}): stopped there; the rows "
              f"before are kept and written")
    v = info["validity"]
    if v["valid_to_the_end"]:
        print("valid to the end of the run (no law beyond its rising branch, no element beyond its failure force, no "
              "level beyond the rotation limit, no C0-C2 moment beyond its tests)")
    elif v["limited_by"]["kind"] == "diverged":
        print(f"valid until {v['valid_until_s'] * 1e3:.1f} ms: the run diverged there; the figures below are the rows "
              f"before it (to {info['results_until_s'] * 1e3:.1f} ms)")
    else:
        first = v["limited_by"]
        print(f"valid until {v['valid_until_s'] * 1e3:.1f} ms: {first['subject']} {first['kind']} "
              f"({first['value']:.4g} against {first['limit']:.4g} {first['unit']}); the figures below are "
              f"the rows before it (to {info['results_until_s'] * 1e3:.1f} ms)")
    extrapolated = v["extrapolated_before_horizon"]
    if extrapolated["count"]:
        first = extrapolated["first"]
        print(f"extrapolated within these results: {extrapolated['count']} law deflections beyond the ranges their "
              f"constants were tested on (first {first['subject']} at {first['time_s'] * 1e3:.1f} ms; each: "
              f"--verbose): those elements' forces are their fitted laws, extrapolated")
    rates = v.get("ligament_strain_rates")
    if rates and rates["peaks_before_horizon"]:
        name, fastest = max(rates["peaks_before_horizon"].items(), key=lambda item: item[1]["peak_per_s"])
        law = ("the rate factor was calibrated up to" if rates["velocity_term"] else
               "the velocity term is off: their laws are quasi-static, for")
        print(f"ligaments through failure stretched at up to {fastest['peak_per_s']:.3g} /s within these results "
              f"({name} at {fastest['time_s'] * 1e3:.1f} ms; {law} {fastest['limit_per_s']:g} /s; each: the JSON "
              f"summary's validity.ligament_strain_rates)")
    if v.get("facets_open_from_s") is not None:
        print(f"unilateral facets (--facet contact): open from {v['facets_open_from_s'] * 1e3:.1f} ms "
              f"(information; every opening: --verbose)")
    elif v.get("facets_in_tension_from_s") is not None:
        print(f"bilateral facets in tension (F8 < 0) from {v['facets_in_tension_from_s'] * 1e3:.1f} ms: they "
              f"would separate (--facet contact lets them open)")
    print(f"head rotation peak {_angle(h['rotation_peak_deg'])} deg at {h['rotation_peak_time_s'] * 1e3:.1f} ms; "
          f"angular velocity peak {_fixed(h['angular_velocity_peak_rad_s'], 1)} rad/s; "
          f"CG x acceleration peak {_fixed(h['cg_acceleration_x_peak_g'], 1)} g")
    nic = info["nic"]
    nic_text = "none (a one-row pulse)" if nic["max_m2_s2"] is None else f"{_fixed(nic['max_m2_s2'], 2)} m^2/s^2"
    print(f"Nij {n['value']:.3f} ({n['mode']}) at {n['time_s'] * 1e3:.1f} ms; NIC {nic_text} (not judged: "
          f"{nic['not_judged_because']})")
    low = info["element_margins"]["lowest"]
    if low is not None:
        print(f"lowest ligament margin (failure / peak force) {low['margin']:.2f}: {low['element']} at "
              f"{low['level']} ({low['peak_N']:.0f} N against {low['failure_N']:.0f} N)")
    if "nbdl" in info:
        severity = severity_of_pulse(info["pulse"])
        _print_rotation(f"NBDL {severity.label if severity else ''} volunteers' mean head rotation",
                        info["nbdl"]["head_rotation"], "volunteers_mean", "mean")
        print("  (a muscled neck against tensed volunteers)" if info["assumptions"][0].startswith("muscled") else
              "  (a passive neck against tensed volunteers)")
    if "nbdl_subject" in info:
        _print_rotation(f"NBDL volunteer {info['nbdl_subject']['pid']}'s head rotation", info["nbdl_subject"],
                        "volunteer", "volunteer")
    if "volunteers" in info:
        _print_ratings(info["volunteers"])
    whole = info["whole_run_not_results"]
    if whole is not None:
        w = whole["head"]
        print(f"whole run to {whole['until_s'] * 1e3:.1f} ms (NOT results, past the horizon): head rotation peak "
              f"{_angle(w['rotation_peak_deg'])} deg at {w['rotation_peak_time_s'] * 1e3:.1f} ms")
        for key, who, what in (("nbdl", "volunteers_mean", "mean"), ("nbdl_subject", "volunteer", "volunteer")):
            if key in whole:
                entry = whole[key]["head_rotation"] if key == "nbdl" else whole[key]
                _print_rotation("  whole run (NOT results) against the NBDL " + what, entry, who, what)


def _print_ratings(entry: dict) -> None:
    """The ISO/TS 18571 ratings of the summary's ``volunteers`` (:func:`mjjoint.impact.ratings.volunteers_entry`)."""
    ratings = entry["ratings"]
    if not isinstance(ratings, dict):
        print(f"against {entry['name']}: every channel in volunteers.png; ratings {ratings}")
        return
    for key in ("results", "whole_test"):
        window = ratings[key]
        if window is None:
            continue
        flags = [f for f, on in (("TRUNCATED", window["truncated"]), ("NOT results", window["not_results"])) if on]
        cells = "; ".join(f"{k} {'-' if e['overall'] is None else format(e['overall'], '.3f')}"
                          for k, e in window["channels"].items())
        overall = "-" if window["overall"] is None else f"{window['overall']:.3f}"
        print(f"ISO/TS 18571 against {entry['name']}, {key.replace('_', ' ')} 0-{window['window_s'][1] * 1e3:.1f} ms"
              f"{' (' + ', '.join(flags) + ')' if flags else ''}: overall {overall}; {cells}")


def _volunteers(args: argparse.Namespace, pulse_path) -> Volunteers | None:
    """The volunteers a run is compared with: ``--volunteers DIR``, else the shipped NBDL folder of a shipped NBDL
    pulse (``pulse_path``; None for one volunteer's pulse), none with ``--no-corridors``; ``--rate`` needs them and
    the extra ``ratings``."""
    if args.no_corridors and (args.volunteers is not None or args.rate):
        raise InputError("--no-corridors", "without --volunteers and --rate (they compare with the volunteers)",
                         "--volunteers" if args.volunteers is not None else "--rate")
    if args.rate:
        require_extra("ratings", "impact --rate", ("objective_rating_metrics",))
    if args.volunteers is not None:
        if not args.volunteers.is_dir():
            raise InputError("--volunteers", "a volunteers' folder (channels/ and corridors/)", str(args.volunteers))
        return read_volunteers(args.volunteers)
    severity = severity_of_pulse(pulse_path) if pulse_path is not None and not args.no_corridors else None
    if severity is None:
        if args.rate:
            raise InputError("--rate", "a shipped NBDL pulse or --volunteers DIR (the volunteers to rate against)",
                             str(pulse_path or f"NBDL volunteer {args.nbdl_subject}"))
        return None
    return read_volunteers(severity.path, f"the NBDL {severity.label} frontal volunteers")


def _setting(args: argparse.Namespace) -> tuple[str, float, float | None]:
    """The run's integrator, time step and step safety (:class:`mjjoint.impact.run.Setting`; None: fixed steps):
    ``--timestep``/``--integrator`` as given, fixed steps (the other one today's: RK4,
    :data:`DEFAULT_TIMESTEP`), else the fastest measured setting within ``--accuracy`` (``--precise``: the precise
    setting; default :data:`DEFAULT_SETTING`, with ``--reference`` the precise one, the cross-check's)."""
    explicit = [name for name, given in (("--timestep", args.timestep is not None),
                                         ("--integrator", args.integrator is not None)) if given]
    stated = [name for name, given in (("--accuracy", args.accuracy is not None), ("--precise", args.precise)) if given]
    if (explicit and stated) or len(stated) > 1:
        raise InputError(stated[-1], "one of --accuracy, --precise, or --timestep/--integrator", "/".join(
            explicit + stated))
    if explicit:
        return args.integrator or "RK4", args.timestep if args.timestep is not None else DEFAULT_TIMESTEP, None
    if args.accuracy is not None:
        chosen = setting_for(args.accuracy)
    else:
        chosen = PRECISE_SETTING if args.precise or args.reference else DEFAULT_SETTING
    return chosen.integrator, chosen.timestep, chosen.safety


def _scene(path: Path, facet: str) -> Scene:
    """The head-neck MJCF scene at ``path`` with its facets in mode ``facet``; a joint or chain description (.json) is
    refused with the command that builds its scene (:func:`mjjoint.scene.load.load_model`) and the sweep form."""
    return Scene(load_model(path, expected="impact takes the head-neck MJCF scene (.xml, e.g. assets/head_neck.xml), "
                            "or a chain description .json with --sweep SPEC"), facet=facet)


def _check_reference_rtol(args: argparse.Namespace) -> None:
    """``--reference-rtol``: only with ``--reference``, and a relative tolerance the reference accepts
    (:func:`mjjoint_reference.dynamic.dynamic.check_integrator`: 1e-14 ... 1e-3)."""
    if args.reference_rtol is None:
        return
    if not args.reference:
        raise InputError("--reference-rtol", "only with --reference", args.reference_rtol)
    try:
        check_integrator(METHODS[0], args.reference_rtol)
    except ReferenceInputError as exc:
        raise InputError("--reference-rtol", exc.allowed, exc.got) from None


def _reference(args: argparse.Namespace, scene: Scene, pulse, result, info: dict):
    """``--reference``: the dynamic reference's history and the comparison, put into ``info`` (None without it)."""
    if not args.reference:
        info["reference"] = ("not run (add --reference for the dynamic reference's cross-check, docs/CHAIN.md §8.1; "
                             "minutes for the NBDL pulse's 299 ms)")
        info["assumptions"].append("engine only: the dynamic reference was not run (--reference)")
        return None
    description = head_neck_description(scene.model)
    t_end = float(result.columns["t"][-1])
    facets = FACET_CONTACT[args.facet]
    with progress_bar(int(result.columns["t"].size), "dynamic reference (Radau)") as done:
        try:
            history = reference_impact(description, pulse, duration=t_end, rtol=args.reference_rtol, progress=done,
                                       facets=facets)
        except ReferenceInputError as exc:
            raise InputError(f"--reference: {exc.field}", exc.allowed, exc.got) from None
    away = {"instants": [e.t for e in history.events], "away_bound": BOUNDS["dynamic_unilateral_away"]} \
        if facets == "unilateral" else {}
    comparison = compare_impact(result.columns, history.columns, bound_for(description, facets),
                                column_floors(description["head"]), **away)
    info["reference"] = summary_entry(comparison, history)
    return history, comparison


def _reference_writers(result, history, comparison) -> dict:
    """The writers of ``--reference``'s files (:data:`mjjoint.impact.report.REFERENCE_FILES`) for write_outputs."""
    return {"reference.csv": lambda p: history.write_csv(p, "(the scene's export)"),
            "reference.png": lambda p: overlay_figure(result.columns, history.columns, comparison, p)}


def _print_reference(ref: dict) -> None:
    verdict = "within" if ref["pass"] else "OUTSIDE"
    named = "; ".join(f"{k} {v['relative']:.2g}" for k, v in ref["named"].items())
    w = ref["worst"]
    print(f"dynamic reference ({ref['method']}, rtol {ref['rtol']:g}, {ref['wall_s']:.0f} s): {verdict} the bound "
          f"{ref['bound']:g} of range; {named}; largest {w['column']} {w['relative']:.2g} at {w['at_s'] * 1e3:.1f} ms")
    if "away" in ref:
        a = ref["away"]
        print(f"  away from the facets' {len(a['instants_s'])} openings and closings (rows beyond ±"
              f"{a['window_s'] * 1e3:g} ms of them): bound {a['bound']:g}; largest {a['worst']['column']} "
              f"{a['worst']['away']:.2g}")
    if w["range"] < w["range_floor"]:
        print(f"  ({w['column']}'s range {w['range']:.3g} is below its {w['kind']} floor {w['range_floor']:.3g} (SI, "
              "from the head at rest: DESIGN.md §5), which it is judged against)")
    if w["at_s"] == 0.0:
        print(f"  (at the start: the two static equilibria differ by {w['start']:.2g}; the engine's is converged to "
              "1e-8 of the head's weight)")
    if ref["failure"]:
        print(f"mjjoint: dynamic reference: {ref['failure']}", file=sys.stderr)
