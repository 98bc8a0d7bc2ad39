"""Writing result files completely or not at all."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from mjjoint.errors import InputError


def check_output_file(path: Path, option: str) -> Path:
    """Raise before any work if ``path`` cannot be written: its folder must exist and take a new file."""
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        what = "is a file" if folder.exists() else "does not exist"
        raise InputError(option, f"a file in an existing folder ({folder} {what})", str(path))
    if path.is_dir():
        raise InputError(option, "a file name, not a folder", str(path))
    _check_writable(folder, option, path)
    return path


def check_output_folder(path: Path, option: str, *, new: bool = False) -> Path:
    """Raise before any work if ``path`` cannot be the output folder (created if missing).

    Parameters
    ----------
    path : Path
        The folder.
    option : str
        The option that named it, for the message.
    new : bool
        Whether an existing folder is refused too (a run that must not mix with older results).

    Raises
    ------
    InputError
        If ``path`` is a file, or lies under a file, or cannot take new files (read-only, immutable).
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise InputError(option, "a folder (created if missing), not an existing file", str(path))
    if new and path.exists():
        raise InputError(option, "a folder that does not exist yet", str(path))
    existing = path
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise InputError(option, f"a folder (created if missing); {existing} is a file", str(path))
    _check_writable(existing, option, path)
    return path


def _check_writable(folder: Path, option: str, path: Path) -> None:
    """Raise unless a file can be created in ``folder`` (tried: permissions alone miss immutable folders and root)."""
    try:
        fd, probe = tempfile.mkstemp(prefix=".mjjoint-probe.", dir=folder)
    except OSError as exc:
        raise InputError(option, f"a place that can be written ({folder}: {exc.strerror})", str(path)) from None
    os.close(fd)
    os.unlink(probe)


def write_text_atomic(path: Path, text: str) -> None:
    """Write a text file completely or not at all."""
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(tmp, 0o666 & ~mask)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
