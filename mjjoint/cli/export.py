"""``mjjoint export-joint SCENE.xml``: the joint JSON (MODEL.md §11) of a compiled scene, or the chain
description (docs/CHAIN.md §2) of a chain scene."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from mjjoint import units as unit_conversion
from mjjoint.cli.commands import summary
from mjjoint.cli.options import input_file
from mjjoint.errors import ExitCode
from mjjoint.output.files import check_output_file, write_text_atomic
from mjjoint.scene import params
from mjjoint.scene.export import export_chain, export_joint
from mjjoint.scene.load import load_model


def add_parser(sub) -> None:
    p = sub.add_parser("export-joint", help=summary("export-joint"),
                       description="Export the joint description (schema eddy-c7t1-joint/1), or of a chain scene "
                                   "the chain description (eddy-chain/1, with every moving vertebra's mass "
                                   "properties), from the compiled scene, in float64, so the reference solves "
                                   "exactly the scene's model.")
    p.add_argument("scene", type=input_file, help="MJCF scene")
    p.add_argument("--out", type=Path, help="JSON file to write (default: standard output)")
    p.add_argument("--units", choices=unit_conversion.UNIT_SYSTEMS, default=unit_conversion.SI,
                   help="unit system of the JSON (default N-m-s, the scene's)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.out is not None:
        check_output_file(args.out, "--out")
    model = load_model(args.scene)
    if params.chain_levels(model) is None:
        description, convert = export_joint(model), unit_conversion.joint_dict
    else:
        description, convert = export_chain(model), unit_conversion.chain_dict
    if args.units != description["units"]:
        description = convert(description, args.units)
    text = json.dumps(description, indent=1) + "\n"
    if args.out is None:
        sys.stdout.write(text)
    else:
        write_text_atomic(args.out, text)
        print(f"wrote {args.out}")
    return ExitCode.OK
