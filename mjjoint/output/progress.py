"""Progress of long runs on stderr: a tqdm bar on a terminal, else (a log, a pipe, a batch job) a plain line every
:data:`LINE_INTERVAL_S` seconds."""

from __future__ import annotations

import contextlib
import sys
import time
from collections.abc import Callable, Iterator

from tqdm import tqdm

LINE_INTERVAL_S = 5.0
"""Seconds between two progress lines where stderr is no terminal; a run shorter than this prints none."""


@contextlib.contextmanager
def progress_bar(total: int, description: str) -> Iterator[Callable[[int], None]]:
    """A callable ``done(k)`` that reports ``k`` of ``total`` finished items (``k`` may count a part of one: a float).

    On a terminal a tqdm bar (cleared at the end); elsewhere a line ``mjjoint: DESCRIPTION: k/total (p %), t s`` on
    stderr at most every :data:`LINE_INTERVAL_S` seconds, the first after that long (a short run stays silent).
    """
    stream = sys.stderr
    if stream is not None and stream.isatty():
        bar = tqdm(total=total, desc=description, unit="step", leave=False, mininterval=0.5)

        def done(k: int) -> None:
            bar.update(k - bar.n)

        try:
            yield done
        finally:
            bar.close()
        return
    start = time.monotonic()
    last = [start]

    def line(k: int) -> None:
        now = time.monotonic()
        if now - last[0] >= LINE_INTERVAL_S and stream is not None:
            last[0] = now
            share = f" ({100.0 * k / total:.0f} %)" if total else ""
            count = f"{k:.1f}" if isinstance(k, float) and not k.is_integer() else f"{int(k)}"  # a part of an item
            print(f"mjjoint: {description}: {count}/{total}{share}, {now - start:.0f} s", file=stream, flush=True)

    yield line
