"""Planar geometry of the joint: axis mapping to MuJoCo, rotations and facet curves.

**Axis mapping** (MODEL.md §1 → MuJoCo world)::

        Z (MuJoCo) = y2 (superior)
        |
        |        X (MuJoCo) = −x2 (anterior)      Y (MuJoCo) = z (paper, to the left)
        +------>

The paper's x2 axis points posterior, so a paper vector ``(a, b)`` is the MuJoCo
vector ``(−a, 0, b)``. The paper's z = x2 × y2 is MuJoCo's +Y, so a paper rotation by
θ counter-clockwise (flexion positive) is a MuJoCo rotation by +θ about +Y: the C7
hinge has axis ``0 1 0`` and its angle is γ (flexion positive).

**Facet curves** (MODEL.md §2): a graph ``y = f(x)`` in the facet frame, either a
polynomial ``Σ a_i x^(i−1)`` or a circular arc (centre, radius, upper/lower branch).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from mjjoint.errors import InputError
from mjjoint_reference import InputError as ReferenceInputError
from mjjoint_reference.joint.curves import parse_curve as reference_parse_curve

__all__ = ["Circle", "Curve", "Polynomial", "from_mj", "osculating_circle", "parse_curve", "rot", "to_mj"]


def to_mj(p: Sequence[float]) -> np.ndarray:
    """Paper vector (x2, y2) → MuJoCo vector (X, Y, Z) = (−x2, 0, y2)."""
    return np.array([-float(p[0]), 0.0, float(p[1])])


def from_mj(v: Sequence[float]) -> np.ndarray:
    """MuJoCo vector (X, Y, Z) → paper vector (x2, y2) = (−X, Z)."""
    return np.array([-float(v[0]), float(v[2])])


def rot(t: float) -> np.ndarray:
    """``R(t)`` of MODEL.md §1: counter-clockwise rotation by ``t`` (2×2)."""
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, -s], [s, c]])


@dataclass(frozen=True)
class Polynomial:
    """``y = Σ_i a_i x^(i−1)`` (MODEL.md §2); ``coeffs = (a_1, ..., a_N)``."""

    coeffs: tuple[float, ...]

    def f(self, x: float, order: int = 0) -> float:
        """The ``order``-th derivative of the curve at ``x``."""
        c = _derivative(self.coeffs, order)
        return float(np.polynomial.polynomial.polyval(x, c)) if c.size else 0.0

    def to_json(self) -> dict[str, Any]:
        return {"type": "polynomial", "coeffs": [float(a) for a in self.coeffs]}


@functools.lru_cache(maxsize=256)
def _derivative(coeffs: tuple[float, ...], order: int) -> np.ndarray:
    """Coefficients of the ``order``-th derivative of a polynomial (read-only; cached: the engine evaluates
    the facets at every recorded row)."""
    c = np.polynomial.polynomial.polyder(np.array(coeffs, float), order) if order else np.array(coeffs, float)
    c.flags.writeable = False
    return c


@dataclass(frozen=True)
class Circle:
    """Circular arc ``y = yc ± sqrt(r² − (x − xc)²)``; ``branch`` +1 upper, −1 lower."""

    xc: float
    yc: float
    r: float
    branch: int

    def f(self, x: float, order: int = 0) -> float:
        """The ``order``-th derivative (0, 1 or 2) of the arc at ``x``."""
        u = x - self.xc
        w2 = self.r * self.r - u * u
        if w2 <= 0.0:
            raise InputError("facet circle", f"x within the arc (|x − xc| < r = {self.r:.6g})", x)
        w = math.sqrt(w2)
        s = self.branch
        if order == 0:
            return self.yc + s * w
        if order == 1:
            return -s * u / w
        if order == 2:
            return -s * self.r * self.r / (w2 * w)
        raise InputError("order", "0, 1 or 2 for a circle", order)

    def to_json(self) -> dict[str, Any]:
        return {"type": "circle", "center": [self.xc, self.yc], "radius": self.r,
                "branch": "upper" if self.branch > 0 else "lower"}


Curve = Polynomial | Circle


def parse_curve(spec: Mapping[str, Any], field: str) -> Curve:
    """A facet curve from its JSON form (MODEL.md §11).

    The form is checked by the reference's curve schema (:func:`mjjoint_reference.joint.curves.parse_curve`:
    the same fields, the same messages, DESIGN.md §2a); the curve's geometry is this module's own.

    Raises
    ------
    InputError
        Naming ``field`` for an unknown type, a bad coefficient list, radius or branch.
    """
    try:
        reference_parse_curve(dict(spec) if isinstance(spec, Mapping) else spec, field)
    except ReferenceInputError as exc:
        raise InputError(exc.field, exc.allowed, exc.got) from None
    if spec["type"] == "polynomial":
        return Polynomial(tuple(float(a) for a in spec["coeffs"]))
    (xc, yc), r = spec["center"], spec["radius"]
    return Circle(float(xc), float(yc), float(r), 1 if spec["branch"] == "upper" else -1)


def osculating_circle(curve: Curve, x: float) -> tuple[np.ndarray, float, int]:
    """Osculating circle of a facet curve at ``x``.

    Returns
    -------
    centre : ndarray, shape (2,)
        In the facet frame.
    radius : float
    branch : int
        +1 if the curve is the circle's upper branch there (centre below), −1 if lower.
    """
    s, k = curve.f(x, 1), curve.f(x, 2)
    if k == 0.0:
        raise InputError("facet curve", "a curve with non-zero curvature at the contact", x)
    w = 1.0 + s * s
    radius = w ** 1.5 / abs(k)
    normal_up = np.array([-s, 1.0]) / math.sqrt(w)
    centre = np.array([x, curve.f(x)]) + np.sign(k) * radius * normal_up
    return centre, radius, 1 if k < 0.0 else -1
