"""The dependency versions, and the CPU kernels, the stored results of the regression tests were computed with.

A test that keeps today's results (an impact history bit for bit, a study's Parquet values, a refit's parameters)
holds them exactly where it runs on these versions and the same floating-point kernels. Elsewhere the last bits of
a float may move, and with them anything that counts solver iterations or that an optimiser leaves in a flat
direction: another release of mujoco, numpy or scipy (MuJoCo's own arithmetic, another LAPACK path), or the same
releases on another kind of CPU (numpy's SIMD loops and OpenBLAS's kernels are chosen at run time from the CPU's
features: a refit's parameters moved by 1.4e-6 relative, and a study's Newton iteration count by one, between two
machines with identical versions). There the tests compare what the results mean (:mod:`tests.same_meaning`), and
say so in their docstrings. CI runs both (the newest and the oldest supported versions, .ci/run).
"""

from __future__ import annotations

import ctypes
import glob
import platform
from functools import cache
from importlib.metadata import version
from pathlib import Path

import numpy
import scipy

__all__ = ["RECORDED", "RECORDED_KERNELS", "float_kernels", "on_recorded_versions"]

RECORDED = {"mujoco": "4.2.0", "numpy": "2.4.6", "scipy": "1.17.1"}
"""Package → the version the stored results were computed with (this repository's development machine)."""

RECORDED_KERNELS = {
    "machine": "x86_64",
    "numpy_simd": "AVX AVX2 BMI BMI2 CX16 F16C FMA3 LAHF LZCNT MMX MOVBE POPCNT SSE SSE2 SSE3 SSE41 SSE42 SSSE3 VAES "
                  "VPCLMULQDQ X86_V2 X86_V3",
    "openblas_cores": "Haswell Haswell",
}
"""The development machine's :func:`float_kernels` when the stored results were computed (an AMD EPYC with AVX2,
no AVX-512)."""


def _openblas_cores() -> str:
    """The OpenBLAS core each of numpy's and scipy's bundled libraries chose at load ('?' where not found)."""
    cores = []
    for package in (numpy, scipy):
        libs = Path(package.__file__).parent.parent / f"{package.__name__}.libs"
        names = sorted(glob.glob(str(libs / "*openblas*")))
        core = "?"
        for name in names:
            lib = ctypes.CDLL(name)
            for symbol in ("scipy_openblas_get_corename64_", "scipy_openblas_get_corename", "openblas_get_corename"):
                if hasattr(lib, symbol):
                    getter = getattr(lib, symbol)
                    getter.restype = ctypes.c_char_p
                    core = getter().decode()
                    break
        cores.append(core)
    return " ".join(cores)


@cache
def float_kernels() -> dict[str, str]:
    """What chooses the floating-point kernels at run time: the CPU architecture, the SIMD features numpy found
    (its dispatched loops follow them) and the OpenBLAS cores of numpy and scipy (their BLAS/LAPACK kernels)."""
    try:
        from numpy._core._multiarray_umath import __cpu_features__ as features
    except ImportError:  # numpy < 2
        from numpy.core._multiarray_umath import __cpu_features__ as features
    return {"machine": platform.machine(),
            "numpy_simd": " ".join(sorted(name for name, found in features.items() if found)),
            "openblas_cores": _openblas_cores()}


def on_recorded_versions() -> bool:
    """True where every package of :data:`RECORDED` is installed at its recorded version and the floating-point
    kernels are the recorded ones (:data:`RECORDED_KERNELS`)."""
    return all(version(name) == wanted for name, wanted in RECORDED.items()) and float_kernels() == RECORDED_KERNELS
