"""The compiled residual of the quasi-static equilibrium (``mjjoint/engine/native/equilibrium.c``).

Per load step the unknowns are the free joint positions ``q`` and the facet multipliers ``λ``
(MODEL.md §9); the residual

    r = [(qfrc_passive + qfrc_actuator + Q_load + Jᵀλ)[free], c]

is evaluated in native code from MuJoCo's position stage (the compiled tissue law of Eq 2.1
included), and so are its forward differences along many directions at once: no Python runs
per evaluation. :class:`EquilibriumKernel` holds one problem description (the free dofs, the
loads, the facet rows) and the buffers the C functions write into.
"""

from __future__ import annotations

import ctypes

import mujoco
import numpy as np

from mjjoint.errors import MjjointError
from mjjoint.layout import PROBLEM_FIELDS
from mjjoint.native import library

__all__ = ["EquilibriumKernel"]

_INT_P = ctypes.POINTER(ctypes.c_int)
_NUM_P = ctypes.POINTER(ctypes.c_double)


_TYPES = {"INT": ctypes.c_int, "INT_PTR": _INT_P, "NUM_PTR": _NUM_P}


class _Problem(ctypes.Structure):
    """``mjjProblem`` of ``equilibrium.c``: its fields and types from ``MJJ_PROBLEM`` in ``native/layout.h``."""

    _fields_ = [(name, _TYPES[kind]) for kind, name in PROBLEM_FIELDS]


def _functions() -> tuple:
    lib = library()
    ptr = ctypes.c_void_p
    residual, differences = lib.mjjoint_qs_residual, lib.mjjoint_qs_differences
    residual.restype = differences.restype = ctypes.c_int
    residual.argtypes = [ptr, ptr, ptr, ptr, ptr, ptr, ptr]
    differences.argtypes = [ptr, ptr, ptr, ptr, ptr, ptr, ctypes.c_int, ptr, ctypes.c_double, ptr]
    return residual, differences


class EquilibriumKernel:
    """Residual and coloured forward differences of one scene's quasi-static equilibrium.

    Parameters
    ----------
    model, data : mujoco.MjModel, mujoco.MjData
        The scene (its tissue plugin adds Eq 2.1 in ``mj_passive``).
    free : (n,) int
        Free dof addresses (1-dof joints: the qpos addresses).
    load_bodies, load_sites : (L,) int
        Per level, the body and site the level's load (F13, F23, M3) acts on.
    eq_rows : (neq,) int
        Rows of ``efc_J``/``efc_pos`` that are the facet equalities.
    gap_tendons : (L,) int, gap_sides, gap_targets : (L,) float
        The facet-gap tendon of each level and its limit ``side (target − length) ≥ 0`` (contact mode).
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, free: np.ndarray, load_bodies: np.ndarray,
                 load_sites: np.ndarray, eq_rows: np.ndarray, gap_tendons: np.ndarray, gap_sides: np.ndarray,
                 gap_targets: np.ndarray):
        self._residual, self._differences = _functions()
        self.model, self.data = model, data
        self._m, self._d = ctypes.c_void_p(model._address), ctypes.c_void_p(data._address)
        ints = {k: np.ascontiguousarray(v, dtype=np.intc) for k, v in
                (("free", free), ("load_body", load_bodies), ("load_site", load_sites), ("eq_rows", eq_rows),
                 ("gap_tendon", gap_tendons))}
        nlevel = len(ints["load_body"])
        self.load_ft = np.zeros((nlevel, 6))
        self.closed = np.zeros(nlevel, dtype=np.intc)
        nums = {"load_ft": self.load_ft, "gap_side": np.ascontiguousarray(gap_sides, dtype=float),
                "gap_target": np.ascontiguousarray(gap_targets, dtype=float)}
        self._keep = (ints, nums)  # the structure points into these arrays
        self._problem = _Problem(
            n=len(ints["free"]), free=_ptr(ints["free"], _INT_P), nlevel=nlevel,
            load_body=_ptr(ints["load_body"], _INT_P), load_site=_ptr(ints["load_site"], _INT_P),
            load_ft=_ptr(self.load_ft, _NUM_P), neq=len(ints["eq_rows"]), eq_rows=_ptr(ints["eq_rows"], _INT_P),
            gap_closed=_ptr(self.closed, _INT_P), gap_tendon=_ptr(ints["gap_tendon"], _INT_P),
            gap_side=_ptr(nums["gap_side"], _NUM_P), gap_target=_ptr(nums["gap_target"], _NUM_P))
        self._ref = ctypes.byref(self._problem)
        self.n, self.neq = len(ints["free"]), len(ints["eq_rows"])

    @property
    def rows(self) -> int:
        """Constraint rows now: the equalities and the closed gaps."""
        return self.neq + int(self.closed.sum())

    def set_loads(self, loads: np.ndarray) -> None:
        """Loads (F13, F23, M3) per level, inertial paper components (shape (L, 3) or (3 L,))."""
        loads = np.reshape(loads, (-1, 3))
        self.load_ft[:, 0] = -loads[:, 0]  # paper (x2, y2) → MuJoCo (−X, Z); the moment about Y
        self.load_ft[:, 2] = loads[:, 1]
        self.load_ft[:, 4] = loads[:, 2]

    def set_closed(self, closed: np.ndarray) -> None:
        """Which levels' facet gaps are constraints (contact mode; all False otherwise)."""
        self.closed[:] = 0
        self.closed[: len(closed)] = closed

    def residual(self, q: np.ndarray, lam: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Residual (n + rows,) and constraint Jacobian (rows, nv) at ``q`` (the data are left there)."""
        rows = self.rows
        res, jac = np.empty(self.n + rows), np.empty((rows, self.model.nv))
        q, lam = np.ascontiguousarray(q, dtype=float), np.ascontiguousarray(lam, dtype=float)
        self._check(self._residual(self._m, self._d, self._ref, q.ctypes.data, lam.ctypes.data,
                                   res.ctypes.data, jac.ctypes.data), rows)
        return res, jac

    def differences(self, q: np.ndarray, lam: np.ndarray, base: np.ndarray, directions: np.ndarray,
                    step: float) -> np.ndarray:
        """``(r(q + δ_g) − r(q)) / step`` for every row δ_g of ``directions`` (G, n); (G, n + rows).

        ``base`` is ``r(q)`` (:meth:`residual` at ``q`` and ``lam``). The data are left at a
        perturbed state: evaluate :meth:`residual` before reading them.
        """
        rows = self.rows
        dirs = np.ascontiguousarray(directions, dtype=float)
        out = np.empty((len(dirs), self.n + rows))
        q, lam = np.ascontiguousarray(q, dtype=float), np.ascontiguousarray(lam, dtype=float)
        base = np.ascontiguousarray(base, dtype=float)
        if base.shape != (self.n + rows,):
            raise ValueError(f"base must be the residual, shape ({self.n + rows},); got {base.shape}")
        self._check(self._differences(self._m, self._d, self._ref, q.ctypes.data, lam.ctypes.data, base.ctypes.data,
                                      len(dirs), dirs.ctypes.data, 1.0 / step, out.ctypes.data), rows)
        return out

    def _check(self, got: int, rows: int) -> None:
        if got != rows:
            raise MjjointError(f"quasi-static kernel: {rows} facet constraint rows expected, MuJoCo's constraint "
                               f"rows are not the ones of the scene's set-up (got {got}; nefc {self.data.nefc})")


def _ptr(array: np.ndarray, kind):
    return array.ctypes.data_as(kind)
