"""The full system of Table 2.1: 11 + 4n unknowns (31 for the paper's five elements).

Residual rows (MODEL.md §7)::

    0, 1      y23 − f1(x23), y32 − f2(x32)                      eq 2.15
    2         tangency, exact or small angle                      eq 2.4 / 2.16
    3, 4      f8 − F8 n(x23)                                      eqs 2.12, 2.13 (E3)
    5 ..      d_j − (R_j − I_j), x then y                         eqs 2.5, 2.17, 2.18 (E9)
    5+2n ..   f_j − g_j(d_j, ḋ_j), x then y                       eqs 2.1, 2.14 (E4)
    5+4n ..   C7 force x, y; C7 moment about (2,2)                eqs 2.7, 2.9, 2.11 / 2.24–2.26
    8+4n ..   T1 force x, y; T1 moment about the origin           eqs 2.6, 2.8, 2.10 / 2.21–2.23

solved by Newton's method with the analytic Jacobian and a backtracking line search on
max |residual|.
"""

from __future__ import annotations

import cmath
import math

import numpy as np
from scipy.linalg.lapack import dgetrf, dgetrs

from ..joint.curves import FacetRangeError
from ..joint.model import SolverModel
from .linesearch import RESIDUAL_TOL, line_search
from .step import SolveRecord, StepInput

#: A step is converged when the relative Newton step and max |residual| are below these.
STEP_TOL = 1e-12
MAX_ITERATIONS = 40
#: Keep the Jacobian's factors for the next step only while max |residual| falls faster than this.
CHORD_RATE = 1e-4


class FullSystem:
    """Residual, analytic Jacobian and Newton solver of the full system.

    Parameters
    ----------
    model : SolverModel
    """

    def __init__(self, model: SolverModel):
        self.model = model
        lay = model.layout
        n = model.n
        self.n = n
        self.size = lay.size
        ch = model.channels
        self.comp, self.axial = ch.comp, ch.axial  # the elements of each model (their law channels: ch's order)
        self.comp_rows = np.concatenate([ch.comp, n + ch.comp])  # their x, then y rows among the 2n law rows
        self.nc = len(ch.comp)
        self.exact = model.joint.trig == "exact"
        self.t1 = model.joint.t1_facet
        self.c7 = model.joint.c7_facet
        self.A = model.A
        self.ca, self.sa = float(np.cos(model.alpha)), float(np.sin(model.alpha))
        arm = model.P2 - model.p22  # C7 points relative to the load point, C7 frame
        self.ax, self.ay = arm[:, 0].copy(), arm[:, 1].copy()
        self.P1x, self.P1y = model.P1[:, 0].copy(), model.P1[:, 1].copy()
        self.P2x, self.P2y = model.P2[:, 0].copy(), model.P2[:, 1].copy()
        self.Ix, self.Iy = model.I[:, 0].copy(), model.I[:, 1].copy()
        self.uu = np.concatenate([model.u[ch.comp, 0], model.u[ch.comp, 1]])
        # Row offsets.
        self.r_d = 5
        self.r_law = 5 + 2 * n
        self.r_c7 = 5 + 4 * n
        self.r_t1 = 8 + 4 * n
        j = np.arange(n)
        self.cols_d = np.concatenate([lay.dx.start + j, lay.dy.start + j])
        self.cols_f = np.concatenate([lay.fx.start + j, lay.fy.start + j])
        self.f8x = lay.fx.stop - 1
        self.f8y = lay.fy.stop - 1
        self.rows_law = self.r_law + np.arange(2 * n)
        self.rows_dx = self.r_d + j
        self.rows_dy = self.r_d + n + j
        self.flat_index = self._varying_entries()
        self.J0 = self._constant_jacobian()
        # Scale of each unknown, for the relative step: its family's magnitude at z0.
        z0 = np.abs(model.z0)
        fam = np.empty(self.size)
        for sl in ([0, 1, 2, 3], [lay.F12, lay.F22, lay.F8, *range(lay.fx.start, lay.fy.stop)],
                   [lay.M2], [lay.GAMMA], [*range(lay.dx.start, lay.dy.stop)]):
            fam[sl] = max(z0[sl].max(), 1e-300)
        fam[lay.GAMMA] = max(fam[lay.GAMMA], 1e-3)
        self.scale = fam

    # -- Jacobian structure --------------------------------------------------------------------
    def _varying_entries(self) -> np.ndarray:
        """Flat indices of the entries :meth:`jacobian` writes, in the order it writes them."""
        lay, n = self.model.layout, self.n
        X23, Y23, X32, Y32, G, F8 = lay.X23, lay.Y23, lay.X32, lay.Y32, lay.GAMMA, lay.F8
        c7m, t1m = self.r_c7 + 2, self.r_t1 + 2
        d_rows = list(range(self.r_d, self.r_law))
        entries = [(0, X23), (1, X32), (2, X23), (2, X32), (2, G), (3, F8), (4, F8), (3, X23), (4, X23),
                   (c7m, self.f8x), (c7m, self.f8y), (c7m, G), (c7m, X32), (c7m, Y32),
                   (t1m, self.f8x), (t1m, self.f8y), (t1m, X23), (t1m, Y23)]
        entries += [(r, X32) for r in d_rows] + [(r, Y32) for r in d_rows] + [(r, G) for r in d_rows]
        a = self.axial
        rx, ry = self.rows_law[a], self.rows_law[n + a]
        cx, cy = self.cols_d[a], self.cols_d[n + a]
        entries += list(zip(self.rows_law[self.comp_rows], self.cols_d[self.comp_rows], strict=True))
        for rows, cols in ((rx, cx), (rx, cy), (ry, cx), (ry, cy)):
            entries += list(zip(rows, cols, strict=True))
        entries += [(c7m, c) for c in self.cols_f]
        rows, cols = np.array(entries).T
        return rows * self.size + cols

    def _constant_jacobian(self) -> np.ndarray:
        lay, n, A = self.model.layout, self.n, self.A
        J = np.zeros((self.size, self.size))
        J[0, lay.Y23] = 1.0
        J[1, lay.Y32] = 1.0
        J[2, lay.GAMMA] = 1.0
        J[3, self.f8x] = 1.0
        J[4, self.f8y] = 1.0
        J[self.rows_dx, lay.dx.start + np.arange(n)] = 1.0
        J[self.rows_dy, lay.dy.start + np.arange(n)] = 1.0
        J[self.rows_dx, lay.X23] = -A[0, 0]
        J[self.rows_dx, lay.Y23] = -A[0, 1]
        J[self.rows_dy, lay.X23] = -A[1, 0]
        J[self.rows_dy, lay.Y23] = -A[1, 1]
        J[self.rows_law, self.cols_f] = 1.0
        J[self.r_c7, lay.fx] = 1.0
        J[self.r_c7 + 1, lay.fy] = 1.0
        J[self.r_t1, lay.F12] = 1.0
        J[self.r_t1, lay.fx] = -1.0
        J[self.r_t1 + 1, lay.F22] = 1.0
        J[self.r_t1 + 1, lay.fy] = -1.0
        J[self.r_t1 + 2, lay.M2] = 1.0
        P1 = self.model.P1
        J[self.r_t1 + 2, lay.fx.start + np.arange(n)] = P1[:, 1]
        J[self.r_t1 + 2, lay.fy.start + np.arange(n)] = -P1[:, 0]
        return J

    # -- residual and Jacobian -----------------------------------------------------------------
    def evaluate(self, z, step: StepInput, jacobian: bool = True):
        """Residual (and Jacobian) at ``z``.

        Works with complex ``z`` (``jacobian=False``) for complex-step checks.

        Returns
        -------
        r : ndarray, shape (size,)
        J : ndarray, shape (size, size), or None
        aux : dict
            Law channel deflections ``x``, forces ``P``, ``dP_dx`` and ``dP_dv``.

        Raises
        ------
        FacetRangeError
            If the contact point is off a facet curve.
        """
        r, parts = self.residual(z, step)
        return r, (self.jacobian(parts, step) if jacobian else None), parts["law"]

    def residual(self, z, step: StepInput):
        """The residual rows at ``z`` and the intermediate values the Jacobian reuses."""
        m, n, A = self.model, self.n, self.A
        lib = cmath if np.iscomplexobj(z) else math
        x23, y23, x32, y32, F12, F22, M2, g, F8 = z[:9].tolist()
        f1, s1, k1 = self.t1.derivatives(x23)
        f2, s2, k2 = self.c7.derivatives(x32)
        N1sq = 1.0 + s1 * s1
        N1 = N1sq**0.5
        nx = (-A[0, 0] * s1 + A[0, 1]) / N1
        ny = (-A[1, 0] * s1 + A[1, 1]) / N1
        if self.exact:
            c, s = lib.cos(m.alpha + g), lib.sin(m.alpha + g)
            Mm = (c, -s, s, c)
            tang = g - lib.atan(s1) + lib.atan(s2)
        else:
            q1, q2 = self.sa + g * self.ca, self.ca - g * self.sa
            Mm = (q2, -q1, q1, q2)
            tang = g * (1.0 + s1 * s2) - (s1 - s2)
        M00, M01, M10, M11 = Mm
        Cx = m.p12[0] + A[0, 0] * x23 + A[0, 1] * y23
        Cy = m.p12[1] + A[1, 0] * x23 + A[1, 1] * y23
        qx = self.P2x - x32
        qy = self.P2y - y32
        d = z[self.cols_d]
        f = z[self.cols_f]
        fx, fy = f[:n], f[n:]
        f8x, f8y = z[self.f8x], z[self.f8y]
        # Element law (eq 2.14 component model, or axial), each element in its own model.
        a, nc2 = self.axial, 2 * self.nc
        vx, vy = self.Ix[a] + d[a], self.Iy[a] + d[n + a]
        L = (vx * vx + vy * vy) ** 0.5
        e = (vx / L, vy / L)
        x = np.concatenate([self.uu * d[self.comp_rows], m.kappa[a] * (L - m.L0[a])])
        P, Px, Pv = m.law.evaluate(x, step.velocity(x))
        kP = m.kappa[a] * P[nc2:]
        law_res = np.empty(2 * n, dtype=np.result_type(f, P))
        law_res[self.comp_rows] = f[self.comp_rows] + self.uu * P[:nc2]
        axial_rows = np.concatenate([a, n + a])
        law_res[axial_rows] = f[axial_rows] + np.concatenate([kP * e[0], kP * e[1]])
        # Moment arms about the load point: w_j = M (p2j − p22), w8 = M (c2 − p22).
        wx = M00 * self.ax + M01 * self.ay
        wy = M10 * self.ax + M11 * self.ay
        bx, by = x32 - m.p22[0], y32 - m.p22[1]
        w8x, w8y = M00 * bx + M01 * by, M10 * bx + M11 * by
        F13, F23, M3 = step.loads
        sum_fx, sum_fy = fx.sum() + f8x, fy.sum() + f8y
        r = np.empty(self.size, dtype=np.result_type(z, float))
        r[:5] = (y23 - f1, y32 - f2, tang, f8x - F8 * nx, f8y - F8 * ny)
        r[self.r_d:self.r_law] = d - np.concatenate([Cx - self.P1x + M00 * qx + M01 * qy - self.Ix,
                                                    Cy - self.P1y + M10 * qx + M11 * qy - self.Iy])
        r[self.r_law:self.r_c7] = law_res
        r[self.r_c7:] = (sum_fx + F13, sum_fy + F23,
                         M3 + (wx @ fy - wy @ fx) + w8x * f8y - w8y * f8x,
                         F12 - sum_fx, F22 - sum_fy,
                         M2 - (self.P1x @ fy - self.P1y @ fx + Cx * f8y - Cy * f8x))
        parts = {"scalars": (x23, y23, x32, y32, g, F8, s1, k1, s2, k2, N1sq, N1, nx, ny, Cx, Cy, bx, by,
                             f8x, f8y), "M": Mm, "q": (qx, qy), "f": (fx, fy), "e": e, "L": L,
                 "law": {"x": x, "P": P, "dP_dx": Px, "dP_dv": Pv}}
        return r, parts

    def jacobian(self, parts, step: StepInput) -> np.ndarray:
        """The analytic Jacobian from the intermediate values of :meth:`residual`.

        The varying entries are written in one scatter through ``self.flat_index``; the
        constant ones come from :meth:`_constant_jacobian`.
        """
        m, n, A = self.model, self.n, self.A
        (_x23, _y23, _x32, _y32, g, F8, s1, k1, s2, k2, N1sq, N1, nx, ny, Cx, Cy, bx, by,
         f8x, f8y) = parts["scalars"]
        M00, M01, M10, M11 = parts["M"]
        if self.exact:
            D00, D01, D10, D11 = M01, -M00, M00, M01  # dR(alpha + gamma)/dgamma
            row2 = (-k1 / N1sq, k2 / (1.0 + s2 * s2), 1.0)
        else:
            D00, D01, D10, D11 = -self.sa, -self.ca, self.ca, -self.sa
            row2 = (g * k1 * s2 - k1, g * s1 * k2 + k2, 1.0 + s1 * s2)
        qx, qy = parts["q"]
        fx, fy = parts["f"]
        law = parts["law"]
        dn = F8 * k1 / (N1sq * N1)  # F8 d(n)/dx23 = F8 A (−1, −s1) k1 / N1³
        dwx, dwy = D00 * self.ax + D01 * self.ay, D10 * self.ax + D11 * self.ay
        dw8x, dw8y = D00 * bx + D01 * by, D10 * bx + D11 * by
        scalars = [
            -s1, -s2, *row2, -nx, -ny, (A[0, 0] + A[0, 1] * s1) * dn, (A[1, 0] + A[1, 1] * s1) * dn,
            # C7 moment row: f8x, f8y, gamma, x32, y32
            -(M10 * bx + M11 * by), M00 * bx + M01 * by,
            float(dwx @ fy - dwy @ fx) + dw8x * f8y - dw8y * f8x, M00 * f8y - M10 * f8x, M01 * f8y - M11 * f8x,
            # T1 moment row: f8x, f8y, x23, y23
            Cy, -Cx, -(A[0, 0] * f8y - A[1, 0] * f8x), -(A[0, 1] * f8y - A[1, 1] * f8x),
        ]
        scalars += [M00] * n + [M10] * n + [M01] * n + [M11] * n  # d rows: x32, y32 columns
        kt = law["dP_dx"] + law["dP_dv"] * step.w
        nc2 = 2 * self.nc
        ex, ey = parts["e"]
        ka = kt[nc2:]
        kn = m.kappa[self.axial] * law["P"][nc2:] / parts["L"]  # across the line
        ixy = (ka - kn) * ex * ey
        law_entries = (kt[:nc2], ka * ex * ex + kn * (1 - ex * ex), ixy, ixy, ka * ey * ey + kn * (1 - ey * ey))
        values = np.concatenate((scalars, -(D00 * qx + D01 * qy), -(D10 * qx + D11 * qy), *law_entries,
                                 -(M10 * self.ax + M11 * self.ay), M00 * self.ax + M01 * self.ay))
        J = self.J0.copy()
        J.ravel()[self.flat_index] = values
        return J

    # -- Newton's method -----------------------------------------------------------------------
    def solve(self, z_guess, step: StepInput):
        """Newton's method with backtracking on max |residual| (MODEL.md §7).

        The Jacobian is refreshed whenever an iteration did not reduce max |residual| by
        at least the factor ``CHORD_RATE`` with a full step; otherwise the next step reuses its factors (a chord
        step, which also certifies convergence without one more Jacobian).

        Returns
        -------
        z : ndarray
            The last iterate (the solution when converged).
        record : SolveRecord
        jacobian : ndarray or None
            The last Jacobian computed (within the Newton tolerance of the solution's;
            for the hazard analysis).
        aux : dict or None
            Law channel data at ``z`` (see :meth:`evaluate`).
        """
        record = SolveRecord()
        z = np.array(z_guess, dtype=float)
        try:
            r, parts = self.residual(z, step)
        except FacetRangeError as exc:
            record.reason = f"initial guess off a facet curve: {exc}"
            return z, record, None, None
        rn = float(np.abs(r).max())
        record.residual_inf.append(rn)
        jac = None
        refresh = True
        for _ in range(MAX_ITERATIONS):
            if not math.isfinite(rn):
                record.reason = "non-finite residual"
                break
            if refresh:
                jac = self.jacobian(parts, step)
                lu, piv, info = dgetrf(jac)
                if info > 0:
                    record.reason = "singular Jacobian"
                    break
            delta = dgetrs(lu, piv, -r)[0]
            # A chord step (stale Jacobian) is tried at full length only: refreshed instead of backtracked.
            found = line_search(self.residual, z, delta, rn, step, backtrack=refresh)
            if found is None and refresh:
                record.reason = (f"line search failed: max|residual| {rn:.3e} could not be reduced "
                                 f"along the Newton direction")
                return z, record, jac, parts["law"]
            if not refresh and (found is None or found.rn > max((1.0 - 1e-4) * rn, RESIDUAL_TOL)):
                refresh = True  # discard the chord step
                continue
            lam, trial, r_t, parts_t, rn_t = found.lam, found.z, found.r, found.parts, found.rn
            step_rel = float(np.max(np.abs(lam * delta) / (np.abs(trial) + self.scale)))
            refresh = lam < 1.0 or rn_t > CHORD_RATE * rn
            z, r, parts, rn = trial, r_t, parts_t, rn_t
            record.residual_inf.append(rn)
            record.step_rel.append(step_rel)
            record.damping.append(lam)
            record.iterations += 1
            if step_rel < STEP_TOL and rn < RESIDUAL_TOL:
                record.converged = True
                record.reason = "converged"
                return z, record, jac, parts["law"]
        else:
            record.reason = f"no convergence in {MAX_ITERATIONS} iterations (max|residual| {rn:.3e})"
        return z, record, None, parts["law"]
