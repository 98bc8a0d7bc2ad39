"""Paths and helpers shared by the test modules (import as ``from tests.helpers import ...``)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from mjjoint.cli.app import build_parser, main

#: The checkout's root, its shipped data (``mjjoint/data``) and its scenes (``assets/``).
ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "mjjoint" / "data"
ASSETS = ROOT / "assets"
#: The default scene (parabolic facets, α = −22°) and the exact cross-check scene (circular facets).
DEFAULT = str(ASSETS / "c7t1.xml")
CIRCLE = str(ASSETS / "c7t1_circle.xml")


def run_cli(argv: list[str]) -> int:
    """Run the ``mjjoint`` command line in-process, as a user would (its error handling included)."""
    return int(main([str(a) for a in argv]))


def run_command(argv: list[str]) -> int:
    """Parse ``argv`` with the ``mjjoint`` parser and call the command directly: its errors propagate
    (to test what a command raises, not what the command line prints)."""
    args = build_parser().parse_args([str(a) for a in argv])
    return int(args.func(args))


def no_render_backend(what: str) -> None:
    """A render test found no OpenGL backend: a failure where ``CI`` is set (the CI machine must render; a crash
    once hid behind such a skip), a skip elsewhere. docs/INSTALL.md names the packages a headless machine needs."""
    message = f"no OpenGL backend renders on this machine (EGL, OSMesa; docs/INSTALL.md): {what}"
    if os.environ.get("CI"):
        pytest.fail(f"CI is set and {message}")
    pytest.skip(message)
