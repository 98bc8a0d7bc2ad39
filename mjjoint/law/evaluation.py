"""Vectorised evaluation of Eq 2.1 with its derivatives, and its static inverse (MODEL.md §5)."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mjjoint.law.checks import DEFAULT_FORM, FloatArray, check_form
from mjjoint.law.slack import SlackRule

FORM_CODES = {"off": 0, "x_xdot": 1, "dissipative": 2, "xdot": 3}


def elastic(constants: ArrayLike, x: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """The polynomial part ``A1 + A2 x + A3 x² + A4 x³`` of Eq 2.1 and its derivative.

    Parameters
    ----------
    constants : array_like, shape (..., 5)
        A1..A5; broadcasts against ``x`` over the leading axes.
    x : array_like
        Deflection.

    Returns
    -------
    P0, dP0_dx : ndarray
    """
    a = np.asarray(constants, dtype=float)
    x = np.asarray(x, dtype=float)
    a1, a2, a3, a4 = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    p = a1 + x * (a2 + x * (a3 + x * a4))
    dp = a2 + x * (2.0 * a3 + x * (3.0 * a4))
    return p, dp


def velocity_coefficient(constants: ArrayLike, x: ArrayLike, form: str = DEFAULT_FORM
                         ) -> tuple[FloatArray, FloatArray]:
    """``c(x)`` of the velocity term ``c(x)·v`` and ``dc/dx`` (without slack).

    Parameters
    ----------
    constants : array_like, shape (..., 5)
        A1..A5.
    x : array_like
        Deflection.
    form : str
        One of :data:`VELOCITY_FORMS`.

    Returns
    -------
    c, dc_dx : ndarray
    """
    code = FORM_CODES[check_form(form)]
    a5 = np.asarray(constants, dtype=float)[..., 4]
    x = np.asarray(x, dtype=float)
    return velocity_part(a5, x, code)


def velocity_part(a5: FloatArray, x: FloatArray, code: int) -> tuple[FloatArray, FloatArray]:
    shape = np.broadcast_shapes(np.shape(a5), np.shape(x))
    if code == 0:
        z = np.zeros(shape)
        return z, z.copy()
    if code == 1:
        return np.broadcast_to(a5 * x, shape).copy(), np.broadcast_to(a5, shape).astype(float)
    if code == 2:
        pos = x > 0.0
        return (np.broadcast_to(np.where(pos, a5 * x, 0.0), shape).copy(),
                np.broadcast_to(np.where(pos, a5, 0.0), shape).copy())
    return np.broadcast_to(a5, shape).astype(float), np.zeros(shape)


@dataclass(frozen=True)
class SlackArrays:
    is_ramp: NDArray[np.bool_]
    x_off: FloatArray
    x_lo: FloatArray
    slope: FloatArray


def slack_arrays(rules: Sequence[SlackRule], scalar: bool = False) -> SlackArrays:
    """Per-channel slack parameters, shape (m,), or 0-d arrays for one law (``scalar``)."""
    sl = SlackArrays(
        is_ramp=np.array([r.mode == "ramp" for r in rules]),
        x_off=np.array([r.x_off for r in rules], dtype=float),
        x_lo=np.array([r.x_lo if r.mode == "ramp" else 0.0 for r in rules], dtype=float),
        slope=np.array([r.ramp_slope if r.mode == "ramp" else 0.0 for r in rules], dtype=float),
    )
    if scalar:
        sl = SlackArrays(*(np.asarray(getattr(sl, f.name)[0]) for f in dataclasses.fields(sl)))
    return sl


def evaluate_coded(a: FloatArray, x: FloatArray, v: FloatArray, code: int,
              sl: SlackArrays | None) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Core of Eq 2.1 with the MODEL.md §5 slack rule; ``a`` shape (..., 5) or (m, 5)."""
    p, dp = elastic(a, x)
    c, dc = velocity_part(a[..., 4], x, code)
    if sl is None:
        shape = np.broadcast_shapes(p.shape, c.shape, np.shape(v))
        return (np.broadcast_to(p + c * v, shape).copy(),
                np.broadcast_to(dp + dc * v, shape).copy(),
                np.broadcast_to(c, shape).copy())
    in_ramp = sl.is_ramp & (x > 0.0) & (x < sl.x_lo)
    p = np.where(in_ramp, sl.slope * x, p)
    dp = np.where(in_ramp, sl.slope, dp)
    active = np.where(sl.is_ramp, x > 0.0, x >= sl.x_off)
    total = p + c * v
    keep = active & (total > 0.0)
    shape = np.broadcast_shapes(total.shape, keep.shape)
    return (np.broadcast_to(np.where(keep, total, 0.0), shape).copy(),
            np.broadcast_to(np.where(keep, dp + dc * v, 0.0), shape).copy(),
            np.broadcast_to(np.where(keep, c, 0.0), shape).copy())
