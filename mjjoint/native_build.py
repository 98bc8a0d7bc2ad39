"""How mjjoint's compiled library is built, and the record of what it was built for: one place for both builders.

Two builders make ``libmjjoint_tissue.so`` from ``mjjoint/engine/native/*.c``: ``setup.py`` (at ``pip install``,
against the build environment's mujoco) and :mod:`mjjoint.native` (at ``import mjjoint``, into a per-version
cache, when the installed library does not fit the MuJoCo that runs; docs/INSTALL.md). Both take the sources and
flags from here and leave beside the library its *build record* (``libmjjoint_tissue.json``): the MuJoCo version
and header version it was compiled against and a digest of its sources. Reading the record needs no ``dlopen``: a
library linked against another ``libmujoco.so.X`` cannot even be loaded to ask it.

This module imports nothing of mjjoint, mujoco or numpy (``setup.py`` loads it by path, in an isolated build).
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

__all__ = ["COMPILE_ARGS", "EXPORTS", "NATIVE", "BuildFailure", "compile_library", "compiler", "library_name",
           "mujoco_files", "read_record", "record_path", "sources", "sources_digest", "write_record"]

NATIVE = Path(__file__).resolve().parent / "engine" / "native"
"""The C sources (``*.c``) and their headers (``*.h``)."""

COMPILE_ARGS = ["-O2", "-std=c99"]
"""Compiler flags of both builders (besides position-independent code and the include paths)."""

EXPORTS = ["mjjoint_passive", "mjjoint_header_version", "mjjoint_plugin_slot", "mjjoint_element_laws",
           "mjjoint_qs_residual", "mjjoint_qs_differences", "mjjoint_clock_us", "mjjoint_layout_size",
           "mjjoint_layout_name", "mjjoint_problem_size"]
"""The functions mjjoint calls through ctypes (the plugin registers itself when the library is loaded)."""

_BUILD_TIMEOUT_S = 300


class BuildFailure(RuntimeError):
    """The library could not be compiled here (no compiler, no MuJoCo headers, or the compiler failed)."""


def library_name() -> str:
    """File name of the library: ``libmjjoint_tissue.so`` (``.dylib`` on macOS)."""
    return "libmjjoint_tissue" + (".dylib" if sys.platform == "darwin" else ".so")


def sources(native: Path = NATIVE) -> list[Path]:
    """The C files compiled into the library, in a fixed order."""
    return sorted(native.glob("*.c"))


def sources_digest(native: Path = NATIVE) -> str | None:
    """SHA-256 of the sources and headers (names and contents); None where they are not shipped."""
    files = sorted([*native.glob("*.c"), *native.glob("*.h")])
    if not files:
        return None
    digest = hashlib.sha256()
    for path in files:
        digest.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()


def mujoco_files(mujoco_dir: Path) -> tuple[Path, Path]:
    """The ``include`` directory and the shared ``libmujoco`` of the mujoco package in ``mujoco_dir``."""
    libs = sorted(mujoco_dir.glob("libmujoco.so*")) + sorted(mujoco_dir.glob("libmujoco*.dylib"))
    include = mujoco_dir / "include"
    if not libs or not (include / "mujoco" / "mujoco.h").is_file():
        raise BuildFailure(f"the mujoco package in {mujoco_dir} has no libmujoco or no include/mujoco/mujoco.h")
    return include, libs[0]


def record_path(library: Path) -> Path:
    """The build record beside ``library`` (``libmjjoint_tissue.json``)."""
    return library.with_suffix(".json")


def write_record(library: Path, mujoco_version: str, header_version: int) -> Path:
    """Write the build record of ``library``: built for ``mujoco_version`` (``mujoco.__version__``), its headers'
    ``mjVERSION_HEADER`` and the digest of the sources compiled."""
    path = record_path(library)
    partial = path.with_name(f".{path.name}.{os.getpid()}.partial")
    partial.write_text(json.dumps({"mujoco": mujoco_version, "header_version": int(header_version),
                                   "sources": sources_digest()}, indent=1) + "\n", encoding="utf-8")
    os.replace(partial, path)
    return path


def read_record(library: Path) -> dict | None:
    """The build record of ``library``, or None where it has none (or an unreadable one)."""
    try:
        record = json.loads(record_path(library).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return record if isinstance(record, dict) and isinstance(record.get("mujoco"), str) else None


def compiler() -> str | None:
    """The C compiler: ``$CC`` if set, else the first of cc, gcc, clang on the PATH; None if there is none."""
    chosen = os.environ.get("CC", "").split()
    return next((c for c in (chosen[:1] or ["cc", "gcc", "clang"]) if shutil.which(c)), None)


def compile_library(target: Path, mujoco_dir: Path, mujoco_version: str, header_version: int) -> Path:
    """Compile the library into ``target`` against the mujoco package in ``mujoco_dir``, with its build record.

    Written completely or not at all (compiled beside the target, then renamed), so that processes starting
    together never load half a file.

    Raises
    ------
    BuildFailure
        If there is no compiler or headers, or the compiler fails (its last line of output is quoted).
    """
    cc = compiler()
    if cc is None:
        raise BuildFailure("no C compiler (cc, gcc or clang on the PATH, or $CC)")
    if not sources():
        raise BuildFailure(f"no C sources in {NATIVE}")
    include, libmujoco = mujoco_files(mujoco_dir)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, partial = tempfile.mkstemp(prefix=".building-", suffix=target.suffix, dir=target.parent)
    os.close(fd)
    command = [cc, "-shared", "-fPIC", *COMPILE_ARGS, "-I", str(include), "-I", str(NATIVE),
               *map(str, sources()), str(libmujoco), "-lm", "-o", partial]
    try:
        done = subprocess.run(command, capture_output=True, text=True, timeout=_BUILD_TIMEOUT_S, check=False)
        if done.returncode != 0:
            last = (done.stderr.strip().splitlines() or ["(no output)"])[-1]
            raise BuildFailure(f"{cc} failed (exit {done.returncode}): {last}")
        write_record(target, mujoco_version, header_version)  # first: a reader who sees the library sees it
        os.replace(partial, target)
    except (OSError, subprocess.TimeoutExpired) as exc:
        raise BuildFailure(f"{cc} could not run: {exc}") from exc
    finally:
        if os.path.exists(partial):
            os.unlink(partial)
    return target
