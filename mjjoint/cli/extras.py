"""The optional extras a command needs, checked before it computes anything (docs/INSTALL.md).

``pip install mjjoint`` gives every main command (run, compare, reference, validate, impact and the others);
the extras add what only some need: ``sweep`` (pyarrow for the Parquet results, dask.distributed for a
cluster) and ``video`` (imageio, imageio-ffmpeg: ``view --video``, checked in :mod:`mjjoint.cli.view`).
"""

from __future__ import annotations

import importlib.util

from mjjoint.errors import InputError

__all__ = ["require_extra"]


def require_extra(extra: str, command: str, modules: tuple[str, ...]) -> None:
    """Refuse ``command`` (exit 2, naming the extra) unless every one of ``modules`` is importable.

    Examples
    --------
    >>> try:
    ...     require_extra("sweep", "sweep", ("no_such_module_here",))
    ... except InputError as exc:
    ...     print(exc.allowed, exc.got, sep="; ")
    the optional extra "sweep" installed (pip install "mjjoint[sweep]"); missing no_such_module_here
    """
    missing = [name for name in modules if importlib.util.find_spec(name) is None]
    if missing:
        raise InputError(command, f'the optional extra "{extra}" installed (pip install "mjjoint[{extra}]")',
                         f"missing {', '.join(missing)}")
