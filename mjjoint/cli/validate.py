"""``mjjoint validate [JOINT.json|SCENE.xml] [--out DIR] [--json]``: a joint against published experiments.

Runs the segment test (:mod:`mjjoint.validation.segment`) with the reference solver and the engine, and the
element tests (:mod:`mjjoint.validation.elements`), and compares both with the corridors of the shipped data
(docs/VALIDATION.md). Exit status 0 when every comparison is computed and inside its corridor (PASS); 1 when any
computed one is outside or off its law's rising branch (FAIL); else 3 when a step the solver did not reach leaves
one not computed (INCOMPLETE); 2 for bad input (naming the file). A chain description is judged level by level
(:func:`mjjoint.validation.levels.validate_chain`, the protocol of ``mjjoint segment-test``).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

from mjjoint import units as unit_conversion
from mjjoint.cli.commands import summary
from mjjoint.cli.options import input_file
from mjjoint.errors import InputError
from mjjoint.output.files import check_output_folder, staged_folder, write_text_atomic
from mjjoint.resources import data_path

DEFAULT_JOINT = "c7t1_paper.json"


def add_parser(sub) -> None:
    p = sub.add_parser("validate", help=summary("validate"),
                       description="Segment test (pure flexion/extension moments 0-3.5 N m under 50 N axial "
                                   "compression, quasi-static, velocity term off; reference and engine) and element "
                                   "tests (each ligament law over its data's range) against the corridors of the "
                                   "shipped Nightingale (NHTSA) and Mattucci data. Exit 0 when every comparison is "
                                   "computed and inside its corridor; 1 when any is outside or off its law's "
                                   "rising branch; else 3 when one was not computed (the solver stopped); 2 for "
                                   "bad input.")
    p.add_argument("joint", nargs="?", type=input_file,
                   help=f"joint JSON, single-joint MJCF scene, or chain description JSON (every level's segment test "
                        f"and element tests against that level's data) (default: the paper's joint, {DEFAULT_JOINT})")
    p.add_argument("--out", type=Path, help="folder for validation.json, table.txt and the figures (created)")
    p.add_argument("--json", action="store_true", help="print the JSON summary instead of the table")
    p.set_defaults(func=run)


def _read_joint(path: Path) -> tuple[dict, str | None]:
    """The joint description of ``path`` (JSON or scene) and the scene path, if it is one."""
    if path.suffix.lower() == ".xml":
        from mjjoint.scene.export import export_joint
        from mjjoint.scene.load import load_model
        from mjjoint.scene.params import chain_levels

        model = load_model(path)
        if chain_levels(model) is not None:
            raise InputError("(scene)", "a single-joint scene (a chain has no C7-T1 segment test)", "a chain",
                             str(path))
        return export_joint(model), str(path)
    from mjjoint_reference.formats.io import read_json

    obj = read_json(str(path), "joint")
    if not isinstance(obj, dict):
        raise InputError("(top level)", "a JSON object (schema eddy-c7t1-joint/1)", type(obj).__name__, str(path))
    return obj, None


def _is_chain(path: Path) -> bool:
    """Whether ``path`` is a chain description (JSON with ``levels``); chain scenes are refused by
    :func:`_read_joint` as before."""
    if path.suffix.lower() == ".xml":
        return False
    from mjjoint_reference.formats.io import read_json

    obj = read_json(str(path), "joint")
    return isinstance(obj, dict) and "levels" in obj


def validate(path: Path, progress=None):
    """The :class:`~mjjoint.validation.report.Report` of the joint at ``path``."""
    from mjjoint.model.joint import parse_joint
    from mjjoint.scene.build import write_scene
    from mjjoint.scene.configure import Options
    from mjjoint.validation.data import load_ligament_curves, load_segment_curves
    from mjjoint.validation.elements import element_test
    from mjjoint.validation.report import Report, segment_corridor
    from mjjoint.validation.segment import run_engine, run_reference, run_unilateral
    from mjjoint_reference import parse_joint as reference_joint

    obj, scene = _read_joint(path)
    try:
        joint = reference_joint(obj)
        options = Options.of(parse_joint(obj))
    except InputError as exc:
        raise InputError(exc.field, exc.allowed, exc.got, str(path)) from None
    except ValueError as exc:  # the reference's InputError is a ValueError too
        raise InputError("(joint)", "a valid joint description", str(exc), str(path)) from None
    segments = load_segment_curves()
    ligaments = load_ligament_curves()
    runs, engine, unilateral = {}, {}, {}
    with tempfile.TemporaryDirectory() as tmp:
        for direction in ("flexion", "extension"):
            run = run_reference(joint, direction)
            runs[direction] = run
            where = scene
            if where is None:
                where = str(Path(tmp) / f"{direction}.xml")
                row0 = unit_conversion.loads(run.loads[:1], run.units, unit_conversion.SI)[0, 1:]
                write_scene(obj, where, tuple(float(v) for v in row0))
            engine[direction] = run_engine(where, run, options)
            if run.facet_force.size and np.any(run.facet_force < 0.0):
                unilateral[direction] = run_unilateral(joint, run, where, options)
            if progress:
                progress(direction)
    tests, untested = [], []
    for e in obj.get("elements", []):
        t = element_test(e.get("name", ""), e["constants"], e.get("kind", "tension"), joint.slack, joint.units,
                         ligaments)
        (tests.append(t) if t is not None else untested.append(e.get("name", f"id {e.get('id')}")))
    calibration = obj.get("calibration", {})
    fitted = list(calibration.get("fitted_on", [])) if isinstance(calibration, dict) else []
    corridors = {d: segment_corridor(segments, d) for d in ("flexion", "extension")}
    return Report(path.name, runs, engine, corridors, segments, tests, untested, fitted, unilateral).build()


def run(args: argparse.Namespace) -> int:
    path = args.joint if args.joint is not None else data_path(DEFAULT_JOINT)
    if not path.is_file():
        raise InputError("JOINT", "an existing joint JSON or scene file", str(path))
    if args.out is not None:
        check_output_folder(args.out, "--out")
    if _is_chain(path):  # a chain description or scene: every level's segment test (mjjoint/validation/levels.py)
        from mjjoint.validation.levels import validate_chain

        summary, table, code = validate_chain(path)
        text = json.dumps(summary, indent=1, allow_nan=False) + "\n"
        if args.out is not None:
            args.out.mkdir(parents=True, exist_ok=True)
            write_text_atomic(args.out / "validation.json", text)
            write_text_atomic(args.out / "table.txt", table + "\n")
        sys.stdout.write(text if args.json else table + "\n")
        return code
    report = validate(path)
    summary = report.as_json()
    text = json.dumps(summary, indent=1, allow_nan=False) + "\n"
    if args.out is not None:
        with staged_folder(args.out) as stage:  # all or nothing (mjjoint.output.files)
            write_text_atomic(stage / "validation.json", text)
            write_text_atomic(stage / "table.txt", report.table() + "\n")
            report.figures(stage)
    sys.stdout.write(text if args.json else report.table() + "\n")
    return report.exit_code
