"""C7's motion on the contact manifold, parametrised by the contact coordinates q = (x23, x32).

The facets stay in contact (bilateral) and tangent (eq 2.4, exact), so C7's pose is a function
of ``q`` alone (MODEL.md §3–§4): ``gamma(q) = atan f1'(x23) − atan f2'(x32)``, the contact point
``C = P12 + A·(x23, f1(x23))`` and every C7 point ``r = C + M(gamma)·(p − (x32, f2(x32)))``.

Facets that open (MODEL.md §17.1) add a third coordinate, the **gap** ``h``: the T1 point ``x23`` and the C7 point
``x32`` keep parallel tangents (the common normal of the two curves) and C7's point lies ``h`` along the T1 normal,
``r = C + h·n(x23) + M(gamma)·(p − c2)``. ``h`` is then the signed distance of the curves along their common normal
(> 0 apart, < 0 overlapping), and the virtual work of a normal force ``F8·n`` at the contact is ``F8·δh``; at
``h = 0`` the pose and its Jacobian's first two columns are the bilateral ones.
:func:`pose` gives positions and their first derivatives ∂/∂q, analytically; the arithmetic
is complex-safe, so the velocity-product terms ``(∂J/∂q · q̇) q̇`` follow by the complex step
along q̇ (:func:`pose_in_motion`), exact to round-off.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..joint.model import SolverModel

#: Complex-step size (any tiny number: no subtractive cancellation).
COMPLEX_STEP = 1e-30

_TURN = np.array([[0.0, -1.0], [1.0, 0.0]])


@dataclass(frozen=True)
class Pose:
    """C7's pose at ``q`` and its first derivatives.

    Attributes
    ----------
    gamma : float
        Rotation of C7 (its frame turns by alpha + gamma).
    dgamma : ndarray, shape (c,)
        ∂gamma/∂q (c = 2 coordinates, or 3 with the gap h).
    C : ndarray, shape (2,)
        Contact point, inertial.
    normal : ndarray, shape (2,)
        T1 facet normal n(x23) (from T1 into C7).
    r : ndarray, shape (k, 2)
        Inertial positions of the C7 points asked for.
    J : ndarray, shape (k, 2, c)
        ∂r/∂q of each point (component, coordinate).
    c1, c2 : ndarray, shape (2,)
        The contact point in the T1 facet frame and in the C7 frame.
    M : ndarray, shape (2, 2)
        C7-frame components to inertial.
    """

    gamma: complex | float
    dgamma: np.ndarray
    C: np.ndarray
    normal: np.ndarray
    r: np.ndarray
    J: np.ndarray
    c1: np.ndarray
    c2: np.ndarray
    M: np.ndarray


def pose(model: SolverModel, q, points: np.ndarray) -> Pose:
    """C7's pose at contact coordinates ``q`` and the positions and Jacobians of ``points``.

    Parameters
    ----------
    model : SolverModel
        With ``trig == "exact"`` (the rotation is a rotation).
    q : (2,) or (3,) array_like
        ``(x23, x32)`` or ``(x23, x32, h)`` (module docstring), real or complex.
    points : ndarray, shape (k, 2)
        C7 points in the C7 frame (x32, y32).
    """
    joint = model.joint
    x23, x32 = q[0], q[1]
    f1, s1, k1 = joint.t1_facet.derivatives(x23)
    f2, s2, k2 = joint.c7_facet.derivatives(x32)
    gamma = np.arctan(s1) - np.arctan(s2)
    dgamma = np.array([k1 / (1.0 + s1 * s1), -k2 / (1.0 + s2 * s2)])
    c, s = np.cos(model.alpha + gamma), np.sin(model.alpha + gamma)
    M = np.array([[c, -s], [s, c]])
    c1, c2 = np.array([x23, f1]), np.array([x32, f2])
    C = model.p12 + model.A @ c1
    arm = (points - c2) @ M.T  # M (p − c2), (k, 2)
    r = C + arm
    turn = arm @ _TURN.T  # dM/dgamma (p − c2) = S M (p − c2)
    t1 = model.A @ np.array([1.0, s1])
    t2 = M @ np.array([1.0, s2])
    J = np.stack([t1[None, :] + turn * dgamma[0], -t2[None, :] + turn * dgamma[1]], axis=-1)
    normal = model.A @ np.array([-s1, 1.0]) / np.sqrt(1.0 + s1 * s1)
    if len(q) == 2:
        return Pose(gamma, dgamma, C, normal, r, J, c1, c2, M)
    h = q[2]
    # dn/dx23 = −(∂gamma_1/∂x23)·t̂1: the normal turns with the T1 tangent
    dnormal = -dgamma[0] * t1 / np.sqrt(1.0 + s1 * s1)
    J = np.concatenate([J, np.broadcast_to(normal, (len(points), 2))[..., None]], axis=-1)
    J[:, :, 0] += h * dnormal
    return Pose(gamma, np.append(dgamma, 0.0), C, normal, r + h * normal, J, c1, c2, M)


def pose_in_motion(model: SolverModel, q, qdot, points: np.ndarray) -> tuple[Pose, np.ndarray, float]:
    """The pose at ``q`` (:func:`pose`), ``(∂J/∂q · q̇) q̇`` of each point (k, 2) and ``(∂²gamma/∂q² q̇) · q̇``.

    One complex evaluation at ``q + i h q̇``: its real part is the pose (to O(h²), far below round-off), its
    imaginary part over h the derivative along q̇ (the complex step).
    """
    h = COMPLEX_STEP
    shifted = pose(model, np.asarray(q, dtype=complex) + 1j * h * np.asarray(qdot), points)
    return real_part(shifted), (shifted.J.imag / h) @ qdot, float((shifted.dgamma.imag / h) @ qdot)


def real_part(p: Pose) -> Pose:
    """The real part of a pose evaluated at complex coordinates."""
    return Pose(float(np.real(p.gamma)), p.dgamma.real, p.C.real, p.normal.real, p.r.real, p.J.real, p.c1.real,
                p.c2.real, p.M.real)
