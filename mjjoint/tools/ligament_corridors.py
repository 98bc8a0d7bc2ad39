"""The ARCGen corridors of Mattucci's full ligament curves: ``mattucci_ligaments/corridors/<ligament>_<group>.csv``.

One corridor per ligament and level with at least :data:`mjjoint.validation.elements.MIN_SPECIMENS` full curves
(the curves the source leaves out of its average left out, a capsular side a curve of its own:
:func:`mjjoint.validation.failure_laws.curves_by_group`), and one of the ligament's curves of every level pooled
(``<ligament>_pooled.csv``), each through :func:`mjjoint.tools.arcgen_corridor.arcgen_corridor` on the curves in mm
and N. They are what a law through failure is judged against (:mod:`mjjoint.validation.arc_corridor`).

With ``--rate high_rate``, the same of the high-rate full curves (``high_rate_full_curves.csv``:
``<ligament>_<group>_high_rate.csv``), which the laws' rate factor is judged against.

``python -m mjjoint.tools.ligament_corridors`` writes them (each file completely or not at all);
``tests/tools/test_ligament_corridors.py`` checks that a shipped one is what this gives. Needs the extra
``mjjoint[ratings]``.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from tqdm import tqdm

from mjjoint.output.files import write_text_atomic
from mjjoint.tools.arcgen_corridor import arcgen_corridor, settings_text
from mjjoint.validation.arc_corridor import COLUMNS, HIGH_RATE, QUASI_STATIC, corridor_path
from mjjoint.validation.data import LIGAMENT_HIGH_RATE_FILE
from mjjoint.validation.elements import MIN_SPECIMENS, POOLED
from mjjoint.validation.failure_laws import curves_by_group

__all__ = ["corridor_text", "groups", "main"]


def groups(rate: str = QUASI_STATIC) -> dict[tuple[str, str], list[tuple[str, np.ndarray, np.ndarray]]]:
    """``{(ligament, level or "pooled"): [(label, x [mm], F [N]), ...]}``: every corridor this module writes at
    ``rate``."""
    out = {}
    for ligament, levels in curves_by_group(rate).items():
        for level in sorted(levels):
            if len(levels[level]) >= MIN_SPECIMENS:
                out[ligament, level] = [(label, x * 1e3, f) for label, x, f in levels[level]]
        out[ligament, POOLED] = [(f"{label} {level}", x * 1e3, f) for level in sorted(levels)
                                 for label, x, f in levels[level]]
    return out


def corridor_text(ligament: str, group: str, curves: Sequence[tuple[str, np.ndarray, np.ndarray]],
                  rate: str = QUASI_STATIC) -> str:
    """The corridor file of ``curves`` (mm, N) at ``rate``: a provenance header, then :data:`COLUMNS`."""
    average, inner, outer = arcgen_corridor(curves)
    rows = np.column_stack([average, inner, outer])
    where = "every level pooled" if group == POOLED else group
    which, source = (("quasi-static", "quasi_static_full_curves.csv") if rate == QUASI_STATIC
                      else ("high-rate", Path(LIGAMENT_HIGH_RATE_FILE).name))
    return (f"# ARCGen characteristic average and corridors (1 SD) of Mattucci's {which} full curves, {ligament}, "
            f"{where}: {len(curves)} curves ({', '.join(label for label, _, _ in curves)}) of "
            f"{source} (README.md), computed by mjjoint.tools.ligament_corridors with "
            f"arcgen-python ({settings_text()})\n"
            "# units: *_mm mm, *_N N; inner and outer together are the corridor's closed boundary\n"
            + ",".join(COLUMNS) + "\n" + "\n".join(",".join(f"{v:.6g}" for v in row) for row in rows) + "\n")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m mjjoint.tools.ligament_corridors",
                                     description=__doc__.split("\n")[0])
    parser.add_argument("--rate", choices=(QUASI_STATIC, HIGH_RATE), default=QUASI_STATIC,
                        help="the curves' rate (default: quasi_static)")
    rate = parser.parse_args(argv).rate
    todo = groups(rate)
    for (ligament, group), curves in tqdm(todo.items(), desc=f"ARCGen corridors, {rate}", unit="corridor"):
        path = corridor_path(ligament, group, rate)
        path.parent.mkdir(parents=True, exist_ok=True)
        write_text_atomic(path, corridor_text(ligament, group, curves, rate))
    print(f"wrote {len(todo)} corridors to {corridor_path('x', 'y').parent}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
