"""The chain system: equilibrium of every moving vertebra, the contact of every level (docs/CHAIN.md §3).

Unknowns, six per moving vertebra k (absolute, so that only neighbours couple)::

    q_k = (O_kx, O_ky, theta_k, x23_k, x32_k, F8_k)

its frame origin and angle in the inertial frame, and the contact coordinates and facet
force of level k (the level below it). Level k joins vertebra k − 1 (angle theta_{k−1},
origin O_{k−1}; the fixed bottom vertebra has theta = 0, O = 0) and vertebra k. Its level
frame sits at rho_k, turned by eta_k, in vertebra k − 1's frame (docs/CHAIN.md §2):
G = R(theta_{k−1} + eta_k), origin O_F = O_{k−1} + R(theta_{k−1}) rho_k. In the level frame
the superior origin is o = Gᵀ(O_k − O_F) and the rotation is
phi = theta_k − theta_{k−1} − eta_k = alpha + gamma (eq 2.3 with the paper's §2.3 frames), so
the level is exactly a single joint (MODEL.md §3–§6) with O3 = o and M = R(phi):

    e   = P12 + A c1(x23) − o − M c2(x32)                          contact (2)
    t   = gamma − atan f1'(x23) + atan f2'(x32)                     tangency, eq 2.4 (1)
    F_k = G (Σ_j f_j + F8 n(x23))                                   force on vertebra k
    m_k = Σ_j (M p2_j) × f_j + (M c2) × f8                          its moment about O_k
    m'_k = −Σ_j (p1_j + rho') × f_j − (c + rho') × f8               moment on vertebra k−1 about O_{k−1}

(c = P12 + A c1, rho' = R(−eta) rho)

with the element forces f_j of MODEL.md §5 from R_j = o + M p2_j − p1_j (inferior-frame
components: a component-model level resolves its components in its level frame, by
default the inferior vertebra's frame). Residual rows of vertebra k: (e, t) of level k, then its equilibrium (eqs 2.7,
2.9, 2.11 for every body of the chain)::

    F_k − F_{k+1} + F_app,k = 0
    m_k + m'_{k+1} + (R(theta_k) p22_k) × F_app,k + M3_k = 0

Rows of vertebra k depend on q_{k−1}, q_k, q_{k+1} only: the Jacobian is block
tridiagonal with 6×6 blocks. It is analytic, built for all levels at once, and solved
as a band matrix (``scipy.linalg.solve_banded``), so a Newton step costs O(n).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import solve_banded

from ..joint.curves import FacetRangeError
from ..quasistatic.full import MAX_ITERATIONS, STEP_TOL
from ..quasistatic.linesearch import RESIDUAL_TOL, line_search
from ..quasistatic.step import SolveRecord, StepInput
from .chain_model import BLOCK, F8, THETA, X23, X32, ChainModel

#: Local level variables, the columns of the level Jacobian: o_x, o_y, phi, x23, x32, F8.
_LOCAL = 6
#: Level outputs, the rows of the level Jacobian: e_x, e_y, t, F_x, F_y (inferior frame), m, m'.
_EX, _EY, _T, _FX, _FY, _MS, _MI = range(7)


def _bsum(index, values, n):
    """Per-level sums of element values (complex values too, for complex-step checks)."""
    if np.iscomplexobj(values):
        return _bsum(index, values.real, n) + 1j * _bsum(index, values.imag, n)
    return np.bincount(index, values, minlength=n)


class ChainSystem:
    """Residual, analytic block-tridiagonal Jacobian and banded Newton solver of a chain.

    Parameters
    ----------
    model : ChainModel
    """

    def __init__(self, model: ChainModel):
        self.model = model
        self.n = n = model.n
        self.size = BLOCK * n
        self.lev = model.level_of
        m = model
        self.P1x, self.P1y = m.P1[:, 0].copy(), m.P1[:, 1].copy()
        self.P2x, self.P2y = m.P2[:, 0].copy(), m.P2[:, 1].copy()
        self.Ix, self.Iy = m.I[:, 0].copy(), m.I[:, 1].copy()
        self.ux, self.uy = m.u[:, 0].copy(), m.u[:, 1].copy()
        # Level-frame origin in the level frame's axes, for moments about the inferior vertebra's origin.
        rho = np.einsum("kji,kj->ki", np.array([[[np.cos(e), -np.sin(e)], [np.sin(e), np.cos(e)]]
                                                for e in m.eta]).reshape(n, 2, 2), m.rho)
        self.rhox, self.rhoy = rho[:, 0].copy(), rho[:, 1].copy()
        self.band, self.flat = self._band_layout()
        q0 = np.abs(m.q0)
        scale = np.empty((n, BLOCK))
        length = max(np.abs(m.P1).max(), np.abs(m.P2).max(), 1e-300)
        scale[:, :2] = max(q0[:, :2].max(), length)
        scale[:, THETA] = max(q0[:, THETA].max(), 1e-3)
        scale[:, X23:X32 + 1] = max(q0[:, X23:X32 + 1].max(), 1e-3 * length)
        scale[:, F8] = max(q0[:, F8].max(), 1e-300)
        self.scale = scale.ravel()

    # -- band storage ---------------------------------------------------------------------------
    def _band_layout(self):
        """Band widths (lower, upper) and the flat band-storage index of every block entry.

        Entries are ordered as :meth:`jacobian` returns them: the n diagonal blocks, the
        n − 1 sub-diagonal blocks (rows of vertebra k, columns of k − 1, only the three
        columns O_x, O_y, theta are nonzero) and the n − 1 super-diagonal blocks (rows of
        the equilibrium of vertebra k, columns of vertebra k + 1).
        """
        n, B = self.n, BLOCK
        r, c = np.meshgrid(np.arange(B), np.arange(B), indexing="ij")
        k = np.arange(n)[:, None, None]
        rows = [k * B + r, k[1:] * B + r[:, :3], k[:-1] * B + r[3:]]
        cols = [k * B + c, (k[1:] - 1) * B + c[:, :3], (k[:-1] + 1) * B + c[3:]]
        lower = 2 * B - 1 if n > 1 else B - 1
        upper = 2 * B - 4 if n > 1 else B - 1
        rows = np.concatenate([x.ravel() for x in rows])
        cols = np.concatenate([x.ravel() for x in cols])
        return (lower, upper), (upper + rows - cols) * self.size + cols

    # -- residual -------------------------------------------------------------------------------
    def residual(self, q, step: StepInput):
        """Residual rows (n, 6) at ``q`` (n, 6) and the values the Jacobian and output reuse.

        ``step.loads`` holds the loads on every moving vertebra, shape (n, 3).

        Raises
        ------
        FacetRangeError
            If a contact point is off a facet curve.
        """
        m, n, lev = self.model, self.n, self.lev
        Ox, Oy, th, x23, x32, F8v = q.T
        below = np.concatenate([[0.0], th[:-1]])  # angle of the inferior vertebra
        cb, sb = np.cos(below), np.sin(below)
        rx, ry = m.rho[:, 0], m.rho[:, 1]
        dOx = Ox - np.concatenate([[0.0], Ox[:-1]]) - (cb * rx - sb * ry)
        dOy = Oy - np.concatenate([[0.0], Oy[:-1]]) - (sb * rx + cb * ry)
        thi = below + m.eta  # angle of the level frame
        phi = th - thi
        gamma = phi - m.alpha
        d1 = np.array([c.derivatives(x) for c, x in zip(m.t1_facets, x23, strict=True)]).reshape(n, 3)
        d2 = np.array([c.derivatives(x) for c, x in zip(m.c7_facets, x32, strict=True)]).reshape(n, 3)
        f1, s1, k1 = d1.T
        f2, s2, k2 = d2.T
        cg, sg = np.cos(thi), np.sin(thi)
        cp, sp = np.cos(phi), np.sin(phi)
        ox, oy = cg * dOx + sg * dOy, -sg * dOx + cg * dOy
        A = m.A
        cx = m.p12[:, 0] + A[:, 0, 0] * x23 + A[:, 0, 1] * f1
        cy = m.p12[:, 1] + A[:, 1, 0] * x23 + A[:, 1, 1] * f1
        bx, by = cp * x32 - sp * f2, sp * x32 + cp * f2
        N1 = np.sqrt(1.0 + s1 * s1)
        nx = (-A[:, 0, 0] * s1 + A[:, 0, 1]) / N1
        ny = (-A[:, 1, 0] * s1 + A[:, 1, 1]) / N1
        f8x, f8y = F8v * nx, F8v * ny
        # Elements of all levels at once.
        ce, se = cp[lev], sp[lev]
        wx = ce * self.P2x - se * self.P2y
        wy = se * self.P2x + ce * self.P2y
        Rx, Ry = ox[lev] + wx - self.P1x, oy[lev] + wy - self.P1y
        dx, dy = Rx - self.Ix, Ry - self.Iy
        c, a = m.channels.comp, m.channels.axial  # each element in its own model
        nc = len(c)
        La = np.sqrt(Rx[a] * Rx[a] + Ry[a] * Ry[a])
        x = np.concatenate([self.ux[c] * dx[c], self.uy[c] * dy[c], m.kappa[a] * (La - m.L0[a])])
        P, Px, Pv = m.law.evaluate(x, step.velocity(x))
        fx, fy = np.empty_like(Rx), np.empty_like(Ry)
        fx[c], fy[c] = -self.ux[c] * P[:nc], -self.uy[c] * P[nc:2 * nc]
        kP = m.kappa[a] * P[2 * nc:] / La
        fx[a], fy[a] = -kP * Rx[a], -kP * Ry[a]
        L = None
        if len(a):  # the axial elements' lengths (NaN for the component-model ones)
            L = np.full_like(Rx, np.nan)
            L[a] = La
        Flx = _bsum(lev, fx, n) + f8x
        Fly = _bsum(lev, fy, n) + f8y
        ms = _bsum(lev, wx * fy - wy * fx, n) + bx * f8y - by * f8x
        M2 = _bsum(lev, self.P1x * fy - self.P1y * fx, n) + cx * f8y - cy * f8x  # about the level origin
        mi = -M2 - (self.rhox * Fly - self.rhoy * Flx)  # on the inferior vertebra, about its origin
        Fx, Fy = cg * Flx - sg * Fly, sg * Flx + cg * Fly
        loads = np.asarray(step.loads, dtype=float).reshape(n, 3)
        ch, sh = np.cos(th), np.sin(th)
        hx = ch * m.p22[:, 0] - sh * m.p22[:, 1]
        hy = sh * m.p22[:, 0] + ch * m.p22[:, 1]
        r = np.empty((n, BLOCK), dtype=np.result_type(q, float))
        r[:, 0] = cx - ox - bx
        r[:, 1] = cy - oy - by
        r[:, 2] = gamma - np.arctan(s1) + np.arctan(s2)
        r[:, 3] = Fx - np.append(Fx[1:], 0.0) + loads[:, 0]
        r[:, 4] = Fy - np.append(Fy[1:], 0.0) + loads[:, 1]
        r[:, 5] = ms + np.append(mi[1:], 0.0) + hx * loads[:, 1] - hy * loads[:, 0] + loads[:, 2]
        level = {"ox": ox, "oy": oy, "cg": cg, "sg": sg, "cp": cp, "sp": sp, "x23": x23, "y23": f1, "s1": s1,
                 "k1": k1, "x32": x32, "y32": f2, "s2": s2, "k2": k2, "cx": cx, "cy": cy, "bx": bx, "by": by,
                 "N1": N1, "nx": nx, "ny": ny, "F8": F8v, "f8x": f8x, "f8y": f8y, "Flx": Flx, "Fly": Fly,
                 "Fx": Fx, "Fy": Fy, "hx": hx, "hy": hy, "gamma": gamma, "M2": M2}
        parts = {"level": level,
                 "element": (wx, wy, Rx, Ry, dx, dy, fx, fy, L), "loads": loads,
                 "law": {"x": x, "P": P, "dP_dx": Px, "dP_dv": Pv}}
        return r, parts

    # -- Jacobian -------------------------------------------------------------------------------
    def _element_stiffness(self, parts, step: StepInput):
        """``K_j = ∂f_j/∂R_j`` (E, 2, 2), inferior-frame components (MODEL.md §5a, §5b)."""
        m = self.model
        law = parts["law"]
        kt = law["dP_dx"] + law["dP_dv"] * step.w
        c, a = m.channels.comp, m.channels.axial
        nc = len(c)
        K = np.zeros((m.E, 2, 2))
        K[c, 0, 0], K[c, 1, 1] = -kt[:nc], -kt[nc:2 * nc]
        if not len(a):
            return K
        _, _, Rx, Ry, _, _, _, _, L = parts["element"]
        ex, ey = Rx[a] / L[a], Ry[a] / L[a]
        ka = kt[2 * nc:]
        kn = m.kappa[a] * law["P"][2 * nc:] / L[a]
        K[a, 0, 0] = -(ka * ex * ex + kn * (1.0 - ex * ex))
        K[a, 1, 1] = -(ka * ey * ey + kn * (1.0 - ey * ey))
        K[a, 0, 1] = K[a, 1, 0] = -(ka - kn) * ex * ey
        return K

    def _level_jacobian(self, parts, step: StepInput) -> np.ndarray:
        """``∂(e, t, F_local, m, m')/∂(o, phi, x23, x32, F8)`` of every level, shape (n, 7, 6)."""
        m, n, lev = self.model, self.n, self.lev
        lv = parts["level"]
        cp, sp, s1, k1, s2, k2, cx, cy, bx, by, N1, nx, ny, F8v, f8x, f8y = (
            lv[key] for key in ("cp", "sp", "s1", "k1", "s2", "k2", "cx", "cy", "bx", "by", "N1", "nx", "ny", "F8",
                                "f8x", "f8y"))
        wx, wy, _, _, _, _, fx, fy, _ = parts["element"]
        K = self._element_stiffness(parts, step)
        A = m.A
        J = np.zeros((n, 7, _LOCAL))
        # Contact e = c − o − M c2.
        J[:, _EX, 0] = J[:, _EY, 1] = -1.0
        J[:, _EX, 2], J[:, _EY, 2] = by, -bx
        a1x, a1y = A[:, 0, 0] + A[:, 0, 1] * s1, A[:, 1, 0] + A[:, 1, 1] * s1  # dc/dx23 = A (1, f1')
        J[:, _EX, 3], J[:, _EY, 3] = a1x, a1y
        m2x, m2y = cp - sp * s2, sp + cp * s2  # d(M c2)/dx32 = M (1, f2')
        J[:, _EX, 4], J[:, _EY, 4] = -m2x, -m2y
        # Tangency.
        J[:, _T, 2] = 1.0
        J[:, _T, 3] = -k1 / (N1 * N1)
        J[:, _T, 4] = k2 / (1.0 + s2 * s2)
        # Element sums: dR/do = 1, dR/dphi = S w = (−w_y, w_x).
        Kw_x = K[:, 0, 0] * -wy + K[:, 0, 1] * wx
        Kw_y = K[:, 1, 0] * -wy + K[:, 1, 1] * wx
        for i in range(2):
            for c in range(2):
                J[:, _FX + i, c] = _bsum(lev, K[:, i, c], n)
            J[:, _MS, i] = _bsum(lev, -wy * K[:, 0, i] + wx * K[:, 1, i], n)
            J[:, _MI, i] = -_bsum(lev, -self.P1y * K[:, 0, i] + self.P1x * K[:, 1, i], n)
        J[:, _FX, 2] = _bsum(lev, Kw_x, n)
        J[:, _FY, 2] = _bsum(lev, Kw_y, n)
        J[:, _MS, 2] = _bsum(lev, -(wx * fx + wy * fy) + wx * Kw_y - wy * Kw_x, n) - (bx * f8x + by * f8y)
        J[:, _MI, 2] = -_bsum(lev, self.P1x * Kw_y - self.P1y * Kw_x, n)
        # Facet force f8 = F8 n(x23), dn/dx23 = A (−1, −f1') f1'' / N1³.
        g = F8v * k1 / N1**3
        dnx, dny = -(A[:, 0, 0] + A[:, 0, 1] * s1) * g, -(A[:, 1, 0] + A[:, 1, 1] * s1) * g
        J[:, _FX, 3] += dnx
        J[:, _FY, 3] += dny
        J[:, _FX, 5], J[:, _FY, 5] = nx, ny
        J[:, _MS, 3] += bx * dny - by * dnx
        J[:, _MS, 4] += m2x * f8y - m2y * f8x
        J[:, _MS, 5] += bx * ny - by * nx
        J[:, _MI, 3] += -(a1x * f8y - a1y * f8x) - (cx * dny - cy * dnx)
        J[:, _MI, 5] += -(cx * ny - cy * nx)
        J[:, _MI] -= self.rhox[:, None] * J[:, _FY] - self.rhoy[:, None] * J[:, _FX]
        return J

    def jacobian(self, parts, step: StepInput) -> np.ndarray:
        """Block entries of the Jacobian, in the order of :meth:`_band_layout`."""
        n = self.n
        ox, oy, cg, sg, Fx, Fy, hx, hy = (parts["level"][key] for key in ("ox", "oy", "cg", "sg", "Fx", "Fy", "hx",
                                                                           "hy"))
        loads = parts["loads"]
        Jl = self._level_jacobian(parts, step)
        # Chain rule to the absolute unknowns of the superior (s) and inferior (i) vertebra.
        Js = np.zeros((n, 7, BLOCK))
        Ji = np.zeros((n, 7, 3))
        Gt = np.stack([np.stack([cg, sg], -1), np.stack([-sg, cg], -1)], 1)  # Gᵀ, (n, 2, 2)
        Js[:, :, :2] = Jl[:, :, :2] @ Gt
        Js[:, :, THETA] = Jl[:, :, 2]
        Js[:, :, X23:] = Jl[:, :, 3:]
        Ji[:, :, :2] = -Js[:, :, :2]
        vx, vy = ox + self.rhox, oy + self.rhoy  # superior origin from the inferior vertebra's, level axes
        Ji[:, :, 2] = Jl[:, :, 0] * vy[:, None] - Jl[:, :, 1] * vx[:, None] - Jl[:, :, 2]
        G = np.transpose(Gt, (0, 2, 1))
        Js[:, _FX:_FY + 1] = G @ Js[:, _FX:_FY + 1]
        Ji[:, _FX:_FY + 1] = G @ Ji[:, _FX:_FY + 1]
        Ji[:, _FX, 2] -= Fy  # dG/dtheta F_local = S F
        Ji[:, _FY, 2] += Fx
        D = np.zeros((n, BLOCK, BLOCK))
        D[:, :3] = Js[:, :3]
        D[:, 3:5] = Js[:, _FX:_FY + 1]
        D[:, 5] = Js[:, _MS]
        D[:-1, 3:5, :3] -= Ji[1:, _FX:_FY + 1]
        D[:-1, 5, :3] += Ji[1:, _MI]
        D[:, 5, THETA] -= hx * loads[:, 0] + hy * loads[:, 1]
        L = np.concatenate([Ji[1:, :3], Ji[1:, _FX:_FY + 1], Ji[1:, _MS:_MS + 1]], axis=1)
        U = np.concatenate([-Js[1:, _FX:_FY + 1], Js[1:, _MI:_MI + 1]], axis=1)
        return np.concatenate([D.ravel(), L.ravel(), U.ravel()])

    def dense_jacobian(self, parts, step: StepInput) -> np.ndarray:
        """The Jacobian as a dense (6n, 6n) matrix (for checks)."""
        (lower, upper), N = self.band, self.size
        ab = np.zeros((lower + upper + 1) * N)
        ab[self.flat] = self.jacobian(parts, step)
        ab = ab.reshape(lower + upper + 1, N)
        J = np.zeros((N, N))
        for i in range(N):
            for j in range(max(0, i - lower), min(N, i + upper + 1)):
                J[i, j] = ab[upper + i - j, j]
        return J

    def _newton_direction(self, r, parts, step: StepInput):
        (lower, upper), N = self.band, self.size
        ab = np.zeros((lower + upper + 1) * N)
        ab[self.flat] = self.jacobian(parts, step)
        try:
            return solve_banded((lower, upper), ab.reshape(lower + upper + 1, N), -r.ravel(),
                                overwrite_ab=True, check_finite=False).reshape(self.n, BLOCK)
        except np.linalg.LinAlgError:
            return None

    # -- Newton's method ------------------------------------------------------------------------
    def solve(self, q_guess, step: StepInput):
        """Newton's method with backtracking on max |residual| (the tolerances of :mod:`.full`).

        Returns
        -------
        q : ndarray, shape (n, 6)
            The last iterate (the solution when converged).
        record : SolveRecord
        parts : dict or None
            The values of :meth:`residual` at ``q``.
        """
        record = SolveRecord()
        q = np.array(q_guess, dtype=float).reshape(self.n, BLOCK)
        try:
            r, parts = self.residual(q, step)
        except FacetRangeError as exc:
            record.reason = f"initial guess off a facet curve: {exc}"
            return q, record, None
        rn = float(np.abs(r).max())
        record.residual_inf.append(rn)
        for _ in range(MAX_ITERATIONS):
            if not math.isfinite(rn):
                record.reason = "non-finite residual"
                break
            delta = self._newton_direction(r, parts, step)
            if delta is None:
                record.reason = "singular Jacobian"
                break
            found = line_search(self.residual, q, delta, rn, step)
            if found is None:
                record.reason = (f"line search failed: max|residual| {rn:.3e} could not be reduced "
                                 "along the Newton direction")
                return q, record, parts
            lam, trial, r_t, parts_t, rn_t = found.lam, found.z, found.r, found.parts, found.rn
            step_rel = float(np.max(np.abs(lam * delta).ravel() / (np.abs(trial).ravel() + self.scale)))
            q, r, parts, rn = trial, r_t, parts_t, rn_t
            record.residual_inf.append(rn)
            record.step_rel.append(step_rel)
            record.damping.append(lam)
            record.iterations += 1
            if step_rel < STEP_TOL and rn < RESIDUAL_TOL:
                record.converged = True
                record.reason = "converged"
                return q, record, parts
        else:
            record.reason = f"no convergence in {MAX_ITERATIONS} iterations (max|residual| {rn:.3e})"
        return q, record, parts
