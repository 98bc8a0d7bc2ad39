"""The ARCGen corridors of a volunteers' folder: ``corridors/<channel>.csv`` from ``channels/<channel>.csv``.

Each channel's volunteers' curves (time, value) go through :func:`mjjoint.tools.arcgen_corridor.arcgen_corridor`
(ARCGen, the package ``arcgen-python``, every setting stated there).

``python -m mjjoint.tools.nbdl_corridors [FOLDER ...]`` (default: the shipped NBDL severities' folders) writes the
corridor files; ``tests/tools/test_nbdl_corridors.py`` checks that the shipped ones are what this gives. Needs the
extra ``mjjoint[ratings]``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from mjjoint.errors import InputError
from mjjoint.impact.volunteers import CHANNELS, SEVERITIES, read_table
from mjjoint.output.files import write_text_atomic
from mjjoint.tools.arcgen_corridor import arcgen_corridor, settings_text

__all__ = ["corridor", "main", "write_corridors"]


def corridor(t_ms: np.ndarray, curves: np.ndarray, names: tuple[str, ...]) -> dict[str, np.ndarray]:
    """The ARCGen average and corridors of ``curves`` (times × volunteers) at times ``t_ms``: six columns
    ``average_t_ms, average, inner_t_ms, inner, outer_t_ms, outer`` (each ``nResamplePoints`` rows of
    :data:`mjjoint.tools.arcgen_corridor.ARCGEN_SETTINGS`)."""
    average, inner, outer = arcgen_corridor([(name, t_ms, curves[:, k]) for k, name in enumerate(names)])
    return {"average_t_ms": average[:, 0], "average": average[:, 1], "inner_t_ms": inner[:, 0],
            "inner": inner[:, 1], "outer_t_ms": outer[:, 0], "outer": outer[:, 1]}


def write_corridors(folder: Path) -> list[Path]:
    """Write ``folder/corridors/<channel>.csv`` for every channel of ``folder/channels``; returns the paths."""
    written = []
    for channel in CHANNELS:
        source = folder / "channels" / f"{channel.key}.csv"
        table = read_table(source, channel.key)
        if "t_ms" not in table:
            raise InputError(f"{channel.key}.t_ms", "a column 't_ms'", list(table), source=str(source))
        names = tuple(k for k in table if k != "t_ms")
        columns = corridor(table["t_ms"], np.column_stack([table[k] for k in names]), names)
        rows = np.column_stack(list(columns.values()))
        text = (f"# ARCGen characteristic average and corridors (1 SD) of channels/{source.name} ({len(names)} "
                f"volunteers), computed by mjjoint.tools.nbdl_corridors with arcgen-python ({settings_text()})\n"
                f"# units: *_t_ms ms, average/inner/outer {channel.unit}\n" + ",".join(columns) + "\n"
                + "\n".join(",".join(f"{v:.6g}" for v in row) for row in rows) + "\n")
        path = folder / "corridors" / f"{channel.key}.csv"
        path.parent.mkdir(parents=True, exist_ok=True)
        write_text_atomic(path, text)
        written.append(path)
    return written


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m mjjoint.tools.nbdl_corridors", description=__doc__.split("\n")[0])
    parser.add_argument("folders", type=Path, nargs="*",
                        help="volunteers' folders (default: the shipped NBDL severities')")
    args = parser.parse_args(argv)
    folders = args.folders or [s.path for s in SEVERITIES.values()]
    for folder in folders:
        for path in write_corridors(folder):
            print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
