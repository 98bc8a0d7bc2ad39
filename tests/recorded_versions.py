"""The dependency versions the stored results of the regression tests were computed with.

A test that keeps today's results (an impact history bit for bit, a study's Parquet values, a refit's parameters)
holds them exactly on these versions. On any other release of mujoco, numpy or scipy the last bits of a float may
move (a different BLAS, another LAPACK path, MuJoCo's own arithmetic), and with them anything that counts solver
iterations or that an optimiser leaves in a flat direction: there the tests compare what the results mean
(:mod:`tests.same_meaning`), and say so in their docstrings. CI runs both (the newest and the oldest supported
versions, .ci/run).
"""

from __future__ import annotations

from importlib.metadata import version

__all__ = ["RECORDED", "on_recorded_versions"]

RECORDED = {"mujoco": "4.2.0", "numpy": "2.4.6", "scipy": "1.17.1"}
"""Package → the version the stored results were computed with (this repository's development machine)."""


def on_recorded_versions() -> bool:
    """True where every package of :data:`RECORDED` is installed at its recorded version."""
    return all(version(name) == wanted for name, wanted in RECORDED.items())
