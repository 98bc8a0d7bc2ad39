"""Runs in MuJoCo: the loaded scene with its compiled tissue forces, quasi-static and dynamic runs, results."""

from mjjoint.engine.scene import Scene

__all__ = ["Scene"]
