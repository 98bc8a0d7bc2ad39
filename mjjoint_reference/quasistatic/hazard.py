"""The velocity-term hazard of MODEL.md §9, judged from the damping matrix.

With the paper's form the damping coefficient of a channel, ``∂P/∂v = A5·x``, is negative
wherever ``x < 0``. Two measures are computed per load step:

* the damping matrix on the two contact coordinates ``q = (x23, x32)``,
  ``C = Σ_i (∂P_i/∂v) g_i g_iᵀ`` with ``g_i = ∂x_i/∂q`` along the contact manifold, and its
  smallest eigenvalue (negative: the matrix is indefinite);
* the modes of the quasi-static rate problem ``J_K δz + J_C δż = 0``, where ``J_K`` and
  ``J_C`` are the parts of the full system's Jacobian (Table 2.1) without and with the
  velocity. With the step Jacobian ``J = J_K + w J_C`` (``w = 1/dt``, implicit scheme), the
  nonzero eigenvalues ``μ`` of ``S = E_dᵀ J⁻¹ E_law B`` give the growth rates
  ``s = w − 1/μ`` and the per-step backward-Euler factor ``1/(1 − s dt) = μ w``.
  A mode with ``s > 0`` grows; the implicit step damps it artificially when ``s dt > 2``,
  so the history it gives is not a converged solution.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..joint.model import SolverModel


@dataclass(frozen=True)
class Hazard:
    """Velocity-term hazard of one load step.

    Attributes
    ----------
    damping_min_eig : float
        Smallest eigenvalue of the damping matrix on (x23, x32) [force·time/length].
    growth_rate : float
        Largest real part of the rate-problem modes [1/time]; 0 when there are none.
    amplification : float
        Backward-Euler factor of that mode over the step (0 on a static step).
    """

    damping_min_eig: float
    growth_rate: float
    amplification: float

    @property
    def stable(self) -> bool:
        return self.growth_rate <= 0.0


def _frame_and_derivative(model: SolverModel, gamma):
    """``M(gamma)`` and ``dM/dgamma`` for an array of rotations, shapes (K, 2, 2)."""
    if model.joint.trig == "exact":
        c, s = np.cos(model.alpha + gamma), np.sin(model.alpha + gamma)
        return np.array([[c, -s], [s, c]]).transpose(2, 0, 1), np.array([[-s, -c], [c, -s]]).transpose(2, 0, 1)
    ca, sa = np.cos(model.alpha), np.sin(model.alpha)
    q1, q2 = sa + gamma * ca, ca - gamma * sa
    dM = np.broadcast_to(np.array([[-sa, -ca], [ca, -sa]]), (len(gamma), 2, 2))
    return np.array([[q2, -q1], [q1, q2]]).transpose(2, 0, 1), dM


def contact_derivatives(model: SolverModel, Z) -> tuple[np.ndarray, np.ndarray]:
    """Derivatives along the contact manifold, parametrised by ``q = (x23, x32)``.

    Parameters
    ----------
    Z : ndarray, shape (K, size)
        States of K load steps.

    Returns
    -------
    g : ndarray, shape (K, m, 2)
        ``∂x_i/∂q`` of every law channel.
    grad : ndarray, shape (K, n, 2, 2)
        ``∂R_j/∂q`` of every element vector (component, coordinate).
    """
    lay, joint = model.layout, model.joint
    x23, x32, gamma = Z[:, lay.X23], Z[:, lay.X32], Z[:, lay.GAMMA]
    _, s1, k1 = joint.t1_facet.derivatives(x23)
    _, s2, k2 = joint.c7_facet.derivatives(x32)
    if joint.trig == "exact":
        dg = np.stack([k1 / (1.0 + s1 * s1), -k2 / (1.0 + s2 * s2)], axis=-1)
    else:
        den = (1.0 + s1 * s2) ** 2
        dg = np.stack([k1 * (1.0 + s2 * s2) / den, -k2 * (1.0 + s1 * s1) / den], axis=-1)
    M, dM = _frame_and_derivative(model, gamma)
    arm = model.P2[None] - Z[:, None, [lay.X32, lay.Y32]]  # (K, n, 2)
    turn = np.einsum("kab,knb->kna", dM, arm)  # dR/dgamma
    t1 = np.einsum("ab,kb->ka", model.A, np.stack([np.ones_like(s1), s1], axis=-1))
    t2 = np.einsum("kab,kb->ka", M, np.stack([np.ones_like(s2), s2], axis=-1))
    grad = np.stack([t1[:, None] + turn * dg[:, None, None, 0], -t2[:, None] + turn * dg[:, None, None, 1]],
                    axis=-1)
    c, a = model.channels.comp, model.channels.axial
    per = model.u[None, c, :, None] * grad[:, c]  # (K, nc, 2, 2)
    e = element_directions(model, Z)[:, a]
    axial = model.kappa[None, a, None] * np.einsum("knc,kncq->knq", e, grad[:, a])
    return np.concatenate([per[:, :, 0], per[:, :, 1], axial], axis=1), grad


def element_directions(model: SolverModel, Z) -> np.ndarray:
    """Unit vectors R_j/|R_j| of the element lines, shape (K, n, 2)."""
    lay = model.layout
    R = model.I[None] + np.stack([Z[:, lay.dx], Z[:, lay.dy]], axis=-1)
    return R / np.linalg.norm(R, axis=-1, keepdims=True)


def analyse(model: SolverModel, Z, dP_dv, J, w) -> list[Hazard]:
    """Damping matrix and rate-problem modes of K converged load steps at once.

    The nonzero eigenvalues of ``S`` equal those of the 2×2 matrix
    ``E_qᵀ J⁻¹ E_law B G_d``: every solution of ``J δz = E_law b`` satisfies the
    linearised kinematic rows, so its deflections are ``G_d δq`` with ``G_d = ∂d/∂q``.

    Parameters
    ----------
    model : SolverModel
    Z : ndarray, shape (K, size)
        Converged states.
    dP_dv : ndarray, shape (K, m)
        Damping coefficients ``∂P/∂v`` of the law channels.
    J : ndarray, shape (K, size, size)
        The full system's step Jacobians at (or within the Newton tolerance of) ``Z``.
    w : ndarray, shape (K,)
        Implicit velocity weight 1/dt of each step (0 for the static or lagged step).
    """
    cv = np.asarray(dP_dv, dtype=float)
    K = len(Z)
    if not np.any(cv):
        return [Hazard(0.0, 0.0, 0.0)] * K
    g, _ = contact_derivatives(model, Z)
    C = np.einsum("kmi,km,kmj->kij", g, cv, g)
    a, b, c = C[:, 0, 0], 0.5 * (C[:, 0, 1] + C[:, 1, 0]), C[:, 1, 1]
    min_eig = 0.5 * (a + c) - np.hypot(0.5 * (a - c), b)
    n, lay = model.n, model.layout
    rows_law = 5 + 2 * n
    rhs = np.zeros((K, lay.size, 2))
    ch = model.channels
    c, a = ch.comp, ch.axial
    nc2 = 2 * len(c)
    uu = np.concatenate([model.u[c, 0], model.u[c, 1]])
    rhs[:, rows_law + np.concatenate([c, n + c])] = (cv[:, :nc2] * uu)[..., None] * g[:, :nc2]
    e = element_directions(model, Z)[:, a]
    per = (cv[:, nc2:] * model.kappa[a])[..., None] * g[:, nc2:]
    rhs[:, rows_law + a] = e[..., :1] * per
    rhs[:, rows_law + n + a] = e[..., 1:] * per
    y = np.linalg.solve(J, rhs)[:, [lay.X23, lay.X32]]
    mu = np.linalg.eigvals(y)  # (K, 2)
    out = []
    for k in range(K):
        m_k = mu[k][np.abs(mu[k]) > 1e-12 * max(np.abs(mu[k]).max(), 1e-300)]
        if m_k.size == 0:
            out.append(Hazard(float(min_eig[k]), 0.0, 0.0))
            continue
        s = w[k] - 1.0 / m_k
        i = int(np.argmax(s.real))
        out.append(Hazard(float(min_eig[k]), float(s[i].real), float((m_k[i] * w[k]).real)))
    return out
