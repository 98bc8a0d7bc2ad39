"""The ``mjjoint`` command line: the entry point, the options commands share, one module per command."""

from mjjoint.cli.app import main

__all__ = ["main"]
