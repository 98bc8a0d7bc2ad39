"""Writing result files completely or not at all."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from mjjoint.errors import InputError


def check_output_file(path: Path, option: str) -> Path:
    """Raise before any work if ``path`` cannot be written: its folder must exist."""
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise InputError(option, f"a file in an existing folder ({folder} does not exist)", str(path))
    if path.is_dir():
        raise InputError(option, "a file name, not a folder", str(path))
    return path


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
