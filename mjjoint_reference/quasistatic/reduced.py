"""The reduced formulation: six unknowns, written independently of :mod:`.full`.

Unknowns ``q = (O3x, O3y, gamma, x23, x32, F8)`` and six equations (MODEL.md §7):

* contact-point coincidence ``P12 + A c1(x23) − O3 − M c2(x32) = 0`` (2);
* tangency: exact, the cross product of the unit facet tangents; small angle, eq 2.16;
* C7 equilibrium, moments about the inertial origin (3).

Element forces come from :meth:`ReducedSystem.element_forces`, not from the full
system's rows. The system is solved with ``scipy.optimize.root`` (``hybr`` on scaled
unknowns with a central-difference Jacobian; ``hybr`` unscaled, then ``lm`` as
fall-backs). The T1 reactions follow explicitly.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import root

from ..joint.curves import FacetRangeError
from ..joint.joint import frame_matrix
from ..joint.model import SolverModel
from .step import SolveRecord, StepInput

#: Accept a solution when its scaled residual is below this.
RESIDUAL_TOL = 1e-11


def _cross(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


class ReducedSystem:
    """Six-unknown reduced system of one joint.

    Parameters
    ----------
    model : SolverModel
    """

    def __init__(self, model: SolverModel):
        self.model = model
        j = model.joint
        self.t1, self.c7 = j.t1_facet, j.c7_facet
        self.exact = j.trig == "exact"
        z0 = model.z0
        lay = model.layout
        length = max(np.abs(model.P1).max(), np.abs(model.P2).max(), 1e-300)
        force = max(np.abs(z0[lay.fx.start:lay.fy.stop]).max(), 1e-300)
        self.q_scale = np.array([length, length, 1.0, length, length, force])
        self.r_scale = np.array([length, length, 1.0, force, force, force * length])

    def element_forces(self, R, step: StepInput):
        """Element forces on C7 (n, 2) from the element vectors ``R`` (n, 2), and law data.

        Component model: the law on ``x_ji = u_ji (R_ji − I_ji)`` with ``f_ji = −u_ji P_ji``;
        axial model: on ``x_j = kappa_j (|R_j| − L0_j)`` with ``f_j = −kappa_j P_j R_j/|R_j|``; each element in its
        own model, the channels in :class:`~..joint.model.Channels`' order.
        """
        m = self.model
        ch = m.channels
        c, a = ch.comp, ch.axial
        L = np.hypot(R[a, 0], R[a, 1])
        x = np.concatenate([(m.u[c] * (R[c] - m.I[c])).T.ravel(), m.kappa[a] * (L - m.L0[a])])
        P, _, Pv = m.law.evaluate(x, step.velocity(x))
        f = np.empty((m.n, 2), dtype=np.result_type(R, P, float))
        f[c] = -m.u[c] * P[:ch.a.start].reshape(2, len(c)).T
        f[a] = -(m.kappa[a] * P[ch.a] / L)[:, None] * R[a]
        return f, {"x": x, "P": P, "dP_dv": Pv}

    def _parts(self, q, step: StepInput):
        m = self.model
        o3 = q[:2]
        gamma, x23, x32, F8 = q[2:]
        f1, s1, _ = self.t1.derivatives(x23)
        f2, s2, _ = self.c7.derivatives(x32)
        M = frame_matrix(m.alpha, gamma, m.joint.trig)
        C = m.p12 + m.A @ np.array([x23, f1])
        gap = C - o3 - M @ np.array([x32, f2])
        if self.exact:
            t1 = m.A @ np.array([1.0, s1]) / np.hypot(1.0, s1)
            t2 = M @ np.array([1.0, s2]) / np.hypot(1.0, s2)
            tangency = _cross(t1, t2)
        else:
            tangency = gamma * (1.0 + s1 * s2) - (s1 - s2)
        r2 = o3 + m.P2 @ M.T
        forces, law = self.element_forces(r2 - m.P1, step)
        normal = m.A @ np.array([-s1, 1.0]) / np.hypot(1.0, s1)
        f8 = F8 * normal
        return gap, tangency, r2, forces, f8, C, o3 + M @ m.p22, law, (x23, f1, x32, f2)

    def residual(self, q, step: StepInput):
        """The six residuals at ``q`` (unscaled)."""
        gap, tangency, r2, forces, f8, C, r22, _, _ = self._parts(q, step)
        F13, F23, M3 = step.loads
        load = np.array([F13, F23])
        force = forces.sum(axis=0) + f8 + load
        moment = M3 + _cross(r2, forces).sum() + _cross(C, f8) + _cross(r22, load)
        return np.array([gap[0], gap[1], tangency, force[0], force[1], moment])

    def q_from_z(self, z):
        """The reduced unknowns of a full state vector (for initial guesses)."""
        m = self.model
        lay = m.layout
        geo = m.geometry(z[lay.X23], z[lay.X32], z[lay.GAMMA])
        return np.array([geo.O3[0], geo.O3[1], z[lay.GAMMA], z[lay.X23], z[lay.X32], z[lay.F8]])

    def solve(self, q_guess, step: StepInput):
        """Solve for q from ``q_guess``.

        Returns
        -------
        q : ndarray, shape (6,)
            The solution; on failure the last attempt's result, or ``q_guess`` if that is
            off a facet curve.
        record : SolveRecord
        """
        record = SolveRecord()
        q_guess = np.asarray(q_guess, dtype=float)

        def unscaled(q):
            try:
                return self.residual(q, step)
            except FacetRangeError:  # off a facet curve: a large residual turns the root finder back
                return np.full(6, 1e6) * self.r_scale

        def scaled(xi):
            return unscaled(q_guess + self.q_scale * xi) / self.r_scale

        def central_jacobian(xi):
            h = 1e-6
            cols = [(scaled(xi + h * e) - scaled(xi - h * e)) / (2 * h) for e in np.eye(6)]
            return np.column_stack(cols)

        attempts = (
            ("hybr, scaled", lambda: root(scaled, np.zeros(6), jac=central_jacobian, method="hybr",
                                          options={"xtol": 1e-14})),
            ("hybr, unscaled", lambda: root(unscaled, q_guess, method="hybr", options={"xtol": 1e-14})),
            ("lm", lambda: root(scaled, np.zeros(6), jac=central_jacobian, method="lm",
                                options={"xtol": 1e-15, "ftol": 1e-15})),
        )
        q = q_guess
        for name, attempt in attempts:
            sol = attempt()
            q = sol.x if name == "hybr, unscaled" else q_guess + self.q_scale * sol.x
            res = float(np.abs(unscaled(q) / self.r_scale).max())
            if res >= 1e6:
                res = np.inf
            record.residual_inf.append(res)
            record.iterations += int(sol.nfev)
            if np.isfinite(res) and res < RESIDUAL_TOL:
                record.converged = True
                record.reason = f"converged ({name})"
                return q, record
        record.reason = f"scipy.optimize.root failed ({sol.message.strip()}); scaled residual {res:.3e}"
        return (q if np.isfinite(res) else q_guess), record

    def state(self, q, step: StepInput):
        """The full state vector z (Table 2.1 order) of a reduced solution, and law data."""
        m = self.model
        lay = m.layout
        _, _, r2, forces, f8, C, _, law, (x23, f1, x32, f2) = self._parts(q, step)
        z = np.empty(lay.size)
        z[lay.X23], z[lay.Y23], z[lay.X32], z[lay.Y32] = x23, f1, x32, f2
        z[lay.GAMMA], z[lay.F8] = q[2], q[5]
        d = r2 - m.P1 - m.I
        z[lay.dx], z[lay.dy] = d[:, 0], d[:, 1]
        z[lay.fx] = np.append(forces[:, 0], f8[0])
        z[lay.fy] = np.append(forces[:, 1], f8[1])
        z[lay.F12], z[lay.F22] = z[lay.fx].sum(), z[lay.fy].sum()
        z[lay.M2] = _cross(m.P1, forces).sum() + _cross(C, f8)
        return z, law
