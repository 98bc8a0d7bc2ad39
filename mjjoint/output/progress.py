"""Progress bars for long runs (tqdm; silent when stderr is not a terminal)."""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator

from tqdm import tqdm


@contextlib.contextmanager
def progress_bar(total: int, description: str) -> Iterator[Callable[[int], None]]:
    """A callable ``done(k)`` that moves a bar to ``k`` of ``total`` finished items."""
    bar = tqdm(total=total, desc=description, unit="step", disable=None, leave=False, mininterval=0.5)

    def done(k: int) -> None:
        bar.update(k - bar.n)

    try:
        yield done
    finally:
        bar.close()
