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

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from mjjoint.errors import InputError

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
        c = np.polynomial.polynomial.polyder(np.array(self.coeffs, float), order) if order else \
            np.array(self.coeffs, float)
        return float(np.polynomial.polynomial.polyval(x, c)) if c.size else 0.0

    def to_json(self) -> dict[str, Any]:
        return {"type": "polynomial", "coeffs": [float(a) for a in self.coeffs]}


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


def _finite(value: Any, field: str) -> float:
    """A finite number (not a bool, not a string), as the reference's curve schema asks."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InputError(field, "a finite number", value)
    return float(value)


def parse_curve(spec: Mapping[str, Any], field: str) -> Curve:
    """A facet curve from its JSON form (MODEL.md §11).

    Raises
    ------
    InputError
        Naming ``field`` for an unknown type, a bad coefficient list, radius or branch.
    """
    if not isinstance(spec, Mapping):
        raise InputError(field, "an object with 'type'", spec)
    kind = spec.get("type")
    if kind == "polynomial":
        coeffs = spec.get("coeffs")
        if not isinstance(coeffs, (list, tuple)) or not coeffs:
            raise InputError(f"{field}.coeffs", "a non-empty list of numbers [a1, a2, ...]", coeffs)
        return Polynomial(tuple(_finite(c, f"{field}.coeffs[{i}]") for i, c in enumerate(coeffs)))
    if kind == "circle":
        center = spec.get("center")
        if not isinstance(center, (list, tuple)) or len(center) != 2:
            raise InputError(f"{field}.center", "a list of two numbers [xc, yc]", center)
        xc, yc = (_finite(c, f"{field}.center[{i}]") for i, c in enumerate(center))
        r = _finite(spec.get("radius"), f"{field}.radius")
        if r <= 0.0:
            raise InputError(f"{field}.radius", "a radius > 0", r)
        branch = spec.get("branch")
        if branch not in ("upper", "lower"):
            raise InputError(f"{field}.branch", "'upper' or 'lower'", branch)
        return Circle(xc, yc, r, 1 if branch == "upper" else -1)
    raise InputError(f"{field}.type", "'polynomial' or 'circle'", kind)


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
