"""``mjjoint paper-tables``: the section 5.1 solution of the default joint beside Tables 5.1/5.2
(computed by :mod:`mjjoint.paper.tables`)."""

from __future__ import annotations

import argparse

from mjjoint.cli.commands import summary
from mjjoint.errors import ExitCode
from mjjoint.paper.numbers import TABLE_5_1, TABLE_5_2
from mjjoint.paper.tables import BOUND, section_5_1_values, table_rows
from mjjoint.resources import DEFAULT_JOINT, DEFAULT_JOINT_M35


def add_parser(sub) -> None:
    p = sub.add_parser("paper-tables", help=summary("paper-tables"),
                       description="Solve the section 5.1 static state of the default joint at alpha = -22 "
                                   "and -35 deg and print F3, F4, F8 and M2 beside Eddy's Tables 5.1 and "
                                   "5.2 with the relative errors.")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    worst = 0.0
    print("Section 5.1 initial solution of the default joint (reference solver) vs Eddy (1977); lb, in·lb")
    print(f"{'table':10} {'alpha':>6} {'qty':4} {'model':>10} {'paper':>10} {'rel. error':>11}  within 0.5 %")
    for joint_file, table in ((DEFAULT_JOINT, TABLE_5_1), (DEFAULT_JOINT_M35, TABLE_5_2)):
        for q, model, printed, rel in table_rows(section_5_1_values(joint_file), table):
            label = "M2*" if q == "M2" else q
            ok = abs(rel) <= BOUND
            worst = max(worst, abs(rel))
            print(f"{table.table:10} {table.alpha_deg:6.0f} {label:4} {model:10.4f} {printed:10.4f} "
                  f"{100 * rel:+10.3f} %  {'yes' if ok else 'NO'}")
        if table.note:
            print(f"  note: {table.note}")
    print("* M2: relative error of the magnitude |M2|")
    print(f"largest relative error {100 * worst:.3f} % (bound 0.5 %)")
    return ExitCode.OK if worst <= BOUND else ExitCode.MISMATCH
