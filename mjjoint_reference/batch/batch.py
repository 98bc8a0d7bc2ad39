"""Many cases of one topology solved as one batch, vectorised over cases (the sweeps' fast path).

The cases of a batch share the *topology* (:func:`topology`): the number, kinds and §5.1 roles
of the elements, the physics options and the facet curve types; everything numeric (α, the
points, the constants, the facet coefficients, the loads) may differ from case to case. The
load times are shared.

Formulation: the full system of Table 2.1 is reduced on the contact manifold. Given the
contact coordinates ``(x23, x32)``, rows 0–2 give ``y23 = f1(x23)``, ``y32 = f2(x32)`` and γ
(exact: ``atan f1' − atan f2'``; small angle: ``(f1' − f2')/(1 + f1' f2')``), the kinematic rows
give the deflections, the law rows the element forces and rows 3–4 ``f8 = F8 n(x23)``; the T1
rows are explicit. What is left are the three C7 equilibrium rows (forces, moment about the
load point, as in :mod:`.full`) in the three unknowns ``q = (x23, x32, F8)`` per case. Newton's
method runs on all cases at once: arrays of shape ``(B, ...)``, the analytic ``(B, 3, 3)``
Jacobians (checked against the complex step, :meth:`BatchModel.complex_step_jacobian`) and
``numpy.linalg.solve`` on the stack, with a per-case backtracking line search on max |residual|
and the tolerances of :mod:`.full` (a case has converged when max |residual| and its next Newton
correction are both below them; that correction is not taken). A case that has converged stops
moving and every operation is element-wise per case (sums included), so a case's result does
not depend, to the last bit, on the other cases of its batch. Time stepping, the initial guess
(extrapolation of the previous states) and the velocity of each step are those of
:func:`.history.solve_bilateral`; a case whose step fails is recorded and stops, the others go on.

The section 5.1 state and the reference vectors (MODEL.md §8) are prepared vectorised as well:
the 3×3 static balance of every case in one stacked solve, and the static inversion of the law
on the rising branch by a safeguarded Newton–bisection over all channels of all cases (explicit
references are taken from :class:`.model.SolverModel`).

Agreement with :func:`.history.solve_bilateral` (full solver) is ≤ 1e-9 relative on every output
(``tests/sweep/test_batch.py``; measured ≤ 5e-11 on the 40-step ramp, seven option sets).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..joint.curves import CircleArc, Polynomial
from ..joint.joint import Joint
from ..joint.model import SolverModel
from ..law.law import LawSet
from ..quasistatic.full import MAX_ITERATIONS, STEP_TOL
from ..quasistatic.history import extrapolated_guess, velocity_input
from ..quasistatic.linesearch import MIN_DAMPING, RESIDUAL_TOL

__all__ = ["BatchHistory", "BatchModel", "solve_batch", "topology"]

def topology(joint: Joint) -> tuple:
    """What the cases of one batch must share (everything that is not a number)."""

    def curve(c):
        return ("polynomial", len(c.coeffs)) if isinstance(c, Polynomial) else ("circle", c.branch)

    elements = tuple((e.id, e.kind, e.initial_force == "static", e.component_signs is None)
                     for e in joint.elements)
    return (elements, joint.element_model, joint.trig, joint.law_form, joint.velocity_scheme, joint.slack,
            joint.reference_mode, curve(joint.t1_facet), curve(joint.c7_facet))


def _stack_curve(curves):
    first = curves[0]
    if isinstance(first, Polynomial):
        return Polynomial(tuple(np.array([c.coeffs for c in curves]).T))
    center = np.array([c.center for c in curves])
    return CircleArc((center[:, 0], center[:, 1]), np.array([c.radius for c in curves]), first.branch)


def _derivatives(curve, x):
    """``(f, f', f'')`` of a stacked curve; NaN (not an exception) for a case off its arc."""
    if isinstance(curve, Polynomial):
        return curve.derivatives(x)
    xc = curve.center[0]
    on = np.real((x - xc) ** 2) < curve.radius**2
    values = curve.derivatives(np.where(on, x, xc))
    return tuple(np.where(on, v, np.nan) for v in values)


def _total(a):
    """Sum over the (short) last axis, column by column: faster than ``sum(-1)`` and, unlike a
    matrix product, with a summation order that does not depend on the batch size."""
    out = a[..., 0].copy()
    for k in range(1, a.shape[-1]):
        out += a[..., k]
    return out


def _cross(ax, ay, bx, by):
    return ax * by - ay * bx


class BatchModel:
    """B joints of one topology, prepared for :func:`solve_batch`.

    Parameters
    ----------
    joints : sequence of Joint, length B
        Validated joints of one :func:`topology`.
    first_loads : array_like, shape (B, 3)
        ``(F13, F23, M3)`` of load row 0 per case.

    Attributes
    ----------
    errors : list of (str or None)
        Why a case could not be prepared (e.g. a §5.1 force off the law's rising branch);
        such a case is not solved.
    q0 : ndarray, shape (B, 3)
        Initial ``(x23, x32, F8)``: the section 5.1 state (or the x-ray guess, explicit mode).
    """

    def __init__(self, joints: Sequence[Joint], first_loads):
        self.joints = list(joints)
        first = self.joints[0]
        key = topology(first)
        if any(topology(j) != key for j in self.joints):
            raise ValueError("the joints of a batch must share one topology (see batch.topology)")
        B, n = len(self.joints), len(first.elements)
        self.B, self.n = B, n
        self.joint = first
        self.component = first.element_model == "component"
        self.exact = first.trig == "exact"
        self.m = 2 * n if self.component else n
        self.alpha = np.array([j.alpha for j in self.joints])
        ca, sa = np.cos(self.alpha), np.sin(self.alpha)
        self.A = (ca, -sa, sa, ca)
        self.p12 = np.array([j.t1_facet_origin for j in self.joints])
        self.p22 = np.array([j.c7_load_point for j in self.joints])
        self.P1 = np.array([[e.t1_point for e in j.elements] for j in self.joints])
        self.P2 = np.array([[e.c7_point for e in j.elements] for j in self.joints])
        self.kappa = np.array([e.kappa for e in first.elements], dtype=float)
        self.t1 = _stack_curve([j.t1_facet for j in self.joints])
        self.c7 = _stack_curve([j.c7_facet for j in self.joints])
        self.errors: list[str | None] = [None] * B
        if any(e.law is not None for j in self.joints for e in j.elements):
            raise InputError("elements[].law", "Eq 2.1 elements only in a batch (a law through failure carries a "
                             "damage state along one history: solve it with solve_history)", "law")
        if any(e.element_model not in (None, first.element_model) for j in self.joints for e in j.elements):
            raise InputError("elements[].element_model", "the joint's element model for every element in a batch "
                             "(elements of both models: solve each case with solve_history)", "element_model")
        constants = np.array([[e.constants for e in j.elements] for j in self.joints])
        self.law = self._law(np.concatenate([constants, constants], axis=1) if self.component else constants)
        self.lo = self.law.lo.reshape(B, self.m)
        self.hi = self.law.hi.reshape(B, self.m)
        self._initial_state(np.asarray(first_loads, dtype=float).reshape(B, 3))
        self.scale = np.column_stack([np.maximum(np.abs(self.q0[:, :2]).max(axis=1), 1e-300)] * 2
                                     + [np.maximum(np.abs(self.q0[:, 2]), 1e-300)])

    # -- preparation ----------------------------------------------------------------------------
    def _law(self, constants: np.ndarray) -> LawSet:
        """The law of all B·m channels; a case whose constants have no valid law gets an error."""
        first = self.joint
        try:
            return LawSet(constants.reshape(-1, 5), first.law_form, first.slack)
        except InputError:
            pass  # find the cases at fault
        checked: dict[tuple, str | None] = {}
        for b in range(self.B):
            for row in map(tuple, constants[b]):
                if row not in checked:
                    try:
                        LawSet(np.array([row]), first.law_form, first.slack)
                        checked[row] = None
                    except InputError as exc:
                        checked[row] = f"constants {list(row)}: {exc.allowed}"
                if checked[row] is not None and self.errors[b] is None:
                    self.errors[b] = checked[row]
        good = next((b for b in range(self.B) if self.errors[b] is None), None)
        if good is None:
            raise InputError("constants", f"a valid law in at least one case of the batch ({self.errors[0]})")
        rows = np.array([constants[b] if self.errors[b] is None else constants[good] for b in range(self.B)])
        return LawSet(rows.reshape(-1, 5), first.law_form, first.slack)

    def frame(self, gamma):
        """``M(gamma)`` and ``dM/dgamma`` as component tuples ``(m00, m01, m10, m11)`` (MODEL.md §3)."""
        if self.exact:
            c, s = np.cos(self.alpha + gamma), np.sin(self.alpha + gamma)
            return (c, -s, s, c), (-s, -c, c, -s)
        ca, sa = np.cos(self.alpha), np.sin(self.alpha)
        q1, q2 = sa + gamma * ca, ca - gamma * sa
        return (q2, -q1, q1, q2), (-sa, -ca, ca, -sa)

    def kinematics(self, x23, x32, gamma, f1, f2, s1):
        """Positions at contact coordinates and rotation (MODEL.md §3–§4), arrays (..., B[, n]).

        Returns ``C``, the element vectors ``R``, the C7 points ``r2``, the load point ``r22``
        and the T1 facet normal, each as an (x, y) pair.
        """
        a00, a01, a10, a11 = self.A
        (m00, m01, m10, m11), _ = self.frame(gamma)
        cx = self.p12[:, 0] + a00 * x23 + a01 * f1
        cy = self.p12[:, 1] + a10 * x23 + a11 * f1
        e = (..., None)
        qx, qy = self.P2[..., 0] - x32[e], self.P2[..., 1] - f2[e]
        r2x = cx[e] + m00[e] * qx + m01[e] * qy
        r2y = cy[e] + m10[e] * qx + m11[e] * qy
        bx, by = self.p22[:, 0] - x32, self.p22[:, 1] - f2
        r22 = (cx + m00 * bx + m01 * by, cy + m10 * bx + m11 * by)
        norm = (1.0 + s1 * s1) ** 0.5
        normal = ((-a00 * s1 + a01) / norm, (-a10 * s1 + a11) / norm)
        return (cx, cy), (r2x - self.P1[..., 0], r2y - self.P1[..., 1]), (r2x, r2y), r22, normal

    def _initial_state(self, first_loads: np.ndarray) -> None:
        """Section 5.1 forces, reference vectors I_j and the initial guess (MODEL.md §8)."""
        B = self.B
        x23 = np.array([j.x23_0 for j in self.joints])
        x32 = np.array([j.x32_0 for j in self.joints])
        gamma = np.array([j.gamma_0 for j in self.joints])
        f1, s1, _ = _derivatives(self.t1, x23)
        f2, _, _ = _derivatives(self.c7, x32)
        C, R, r2, r22, normal = self.kinematics(x23, x32, gamma, f1, f2, s1)
        R = np.stack(R, axis=-1)  # (B, n, 2)
        signs = np.array([[e.component_signs or (0, 0) for e in j.elements] for j in self.joints], dtype=float)
        sigma = np.where(signs != 0.0, signs, np.sign(R))
        self.u = self.kappa[:, None] * sigma
        if self.component:
            for b in np.flatnonzero(np.any(sigma == 0.0, axis=(1, 2))):
                self.errors[b] = self.errors[b] or ("a component of R_j is zero at the initial state: "
                                                    "give component_signs")
        if self.joint.reference_mode == "explicit":
            models = [SolverModel(j, first_loads[b]) for b, j in enumerate(self.joints)]
            self.I = np.array([mdl.I for mdl in models])
            self.u = np.array([mdl.u for mdl in models])
            f8 = np.zeros(B)
        else:
            forces, f8 = self._section_5_1(R, r2, r22, C, normal, first_loads)
            self.I = self._reference_from_forces(R, forces)
        self.L0 = np.hypot(self.I[..., 0], self.I[..., 1])
        self.q0 = np.column_stack([x23, x32, f8])

    def _section_5_1(self, R, r2, r22, C, normal, first_loads):
        elements = self.joint.elements
        length = np.hypot(R[..., 0], R[..., 1])
        direction = -self.kappa[:, None] * R / length[..., None]
        static = [k for k, e in enumerate(elements) if e.initial_force == "static"]
        preload = np.array([[0.0 if e.initial_force == "static" else e.initial_force for e in j.elements]
                            for j in self.joints])
        forces = preload[..., None] * direction
        arm = np.stack([r2[0] - r22[0][:, None], r2[1] - r22[1][:, None]], axis=-1)
        cols = [np.column_stack([direction[:, k, 0], direction[:, k, 1],
                                 _cross(arm[:, k, 0], arm[:, k, 1], direction[:, k, 0], direction[:, k, 1])])
                for k in static]
        cols.append(np.column_stack([normal[0], normal[1],
                                     _cross(C[0] - r22[0], C[1] - r22[1], normal[0], normal[1])]))
        mat = np.stack(cols, axis=-1)
        rhs = -np.column_stack([first_loads[:, 0] + forces[..., 0].sum(-1), first_loads[:, 1] + forces[..., 1].sum(-1),
                                first_loads[:, 2] + _cross(arm[..., 0], arm[..., 1], forces[..., 0],
                                                           forces[..., 1]).sum(-1)])
        singular = np.abs(np.linalg.det(mat)) < 1e-14 * np.abs(mat).max(axis=(1, 2)) ** 3
        for b in np.flatnonzero(singular):
            self.errors[b] = self.errors[b] or "the 3x3 section 5.1 system is singular"
        mat[singular] = np.eye(3)
        solution = np.linalg.solve(mat, rhs[..., None])[..., 0]
        for i, k in enumerate(static):
            forces[:, k] = solution[:, i, None] * direction[:, k]
        return forces, solution[:, 2]

    def _reference_from_forces(self, R, forces):
        B, n = self.B, self.n
        if self.component:
            p = np.concatenate([-self.u[..., 0] * forces[..., 0], -self.u[..., 1] * forces[..., 1]], axis=1)
            x = self._invert_static(p.ravel()).reshape(B, 2 * n)
            return R - self.u * np.stack([x[:, :n], x[:, n:]], axis=-1)
        length = np.hypot(R[..., 0], R[..., 1])
        p = -self.kappa * np.einsum("bnc,bnc->bn", forces, R) / length
        x = self._invert_static(p.ravel()).reshape(B, n)
        return R * ((length - self.kappa * x) / length)[..., None]

    def _invert_static(self, p: np.ndarray) -> np.ndarray:
        """Deflections on the rising branch with ``P(x, 0) = p``, all channels at once.

        The batched counterpart of :meth:`.law.LawSet.invert_static` (same bracket and
        errors): Newton's method kept inside a shrinking bracket, bisecting where Newton would
        leave it, to the last bit.
        """
        law = self.law
        zero = np.zeros_like(p)
        lo = law.x_off if law.slack else law.lo
        hi = law.hi
        a = np.where(np.isfinite(lo), lo, np.minimum(hi, 0.0) - 1e3)
        b = np.where(np.isfinite(hi), hi, np.maximum(lo, 0.0) + 1e3)
        g_lo = law.evaluate(a, zero)[0] - p
        g_hi = law.evaluate(b, zero)[0] - p
        for c in np.flatnonzero(~((g_lo <= 0.0) & (g_hi >= 0.0))):
            case = c // self.m
            self.errors[case] = self.errors[case] or (
                f"channel {c % self.m}: an initial force between {g_lo[c] + p[c]:.6g} and {g_hi[c] + p[c]:.6g} "
                f"(the law's rising branch); got {p[c]:.6g}")
        x = np.where(g_lo == 0.0, a, 0.5 * (a + b))
        moving = np.ones(x.shape, dtype=bool)
        for _ in range(200):
            g, dg, _ = law.evaluate(x, zero)
            g = g - p
            a = np.where(g < 0.0, x, a)
            b = np.where(g > 0.0, x, b)
            with np.errstate(divide="ignore", invalid="ignore"):
                newton = x - g / dg
            inside = (newton > a) & (newton < b)
            new = np.where(moving & (g != 0.0), np.where(inside, newton, 0.5 * (a + b)), x)
            moving &= np.abs(new - x) > 2.0 * np.spacing(np.abs(x))  # a channel that has converged stays
            x = new
            if not moving.any():
                break
        return x

    # -- residual ------------------------------------------------------------------------------
    def evaluate(self, q, loads, w, x_prev, v0, *, jacobian: bool = True):
        """The three C7 equilibrium residuals at ``q``, the quantities they came from and their
        analytic Jacobian.

        Parameters
        ----------
        q : ndarray, shape (..., B, 3)
            ``(x23, x32, F8)``; may be complex with ``jacobian=False`` (complex-step checks).
        loads : ndarray, shape (B, 3)
        w : float
            Implicit velocity weight 1/dt (0 on the static and lagged steps).
        x_prev, v0 : ndarray, shape (B, m)
            Law deflections of the previous step and the explicit velocity (:class:`.step.StepInput`).
        jacobian : bool
            Also return ``∂r/∂q`` (B, 3, 3) and ``∂x/∂(x23, x32)`` (B, m, 2) (real ``q`` of shape (B, 3)).

        Returns
        -------
        r : ndarray, shape (..., B, 3)
        parts : dict
            ``f1, f2, gamma, C, f (x, y), f8 (x, y), x, P, dP_dv``.
        J, g : ndarray, or None
        """
        n = self.n
        x23, x32, F8 = q[..., 0], q[..., 1], q[..., 2]
        f1, s1, k1 = _derivatives(self.t1, x23)
        f2, s2, k2 = _derivatives(self.c7, x32)
        if self.exact:
            gamma = np.arctan(s1) - np.arctan(s2)
            g23, g32 = k1 / (1.0 + s1 * s1), -k2 / (1.0 + s2 * s2)
        else:
            den = 1.0 + s1 * s2
            gamma = (s1 - s2) / den
            g23, g32 = k1 * (1.0 + s2 * s2) / den**2, -k2 * (1.0 + s1 * s1) / den**2
        C, (Rx, Ry), (r2x, r2y), r22, normal = self.kinematics(x23, x32, gamma, f1, f2, s1)
        lead = Rx.shape[:-1]
        if self.component:
            ux, uy = self.u[..., 0], self.u[..., 1]
            x = np.concatenate([ux * (Rx - self.I[..., 0]), uy * (Ry - self.I[..., 1])], axis=-1)
        else:
            L = (Rx * Rx + Ry * Ry) ** 0.5
            ex, ey = Rx / L, Ry / L
            x = self.kappa * (L - self.L0)
        v = v0 + w * (x - x_prev)
        flat = (*lead[:-1], -1)
        P, Px, Pv = (a.reshape(x.shape) for a in self.law.evaluate(x.reshape(flat), v.reshape(flat)))
        if self.component:
            fx, fy = -ux * P[..., :n], -uy * P[..., n:]
        else:
            kP = -self.kappa * P / L
            fx, fy = kP * Rx, kP * Ry
        f8x, f8y = F8 * normal[0], F8 * normal[1]
        e = (..., None)
        ax, ay = r2x - r22[0][e], r2y - r22[1][e]  # arms about the load point: M (p2j − p22)
        bx, by = C[0] - r22[0], C[1] - r22[1]  # M (c2 − p22)
        moment = _total(_cross(ax, ay, fx, fy)) + _cross(bx, by, f8x, f8y)
        r = np.stack([_total(fx) + f8x + loads[:, 0], _total(fy) + f8y + loads[:, 1], loads[:, 2] + moment],
                     axis=-1)
        parts = {"f1": f1, "f2": f2, "gamma": gamma, "C": C, "f": (fx, fy), "f8": (f8x, f8y), "x": x, "P": P,
                 "dP_dv": Pv}
        if not jacobian:
            return r, parts, None, None
        # Derivatives along the manifold: columns x23, x32 (F8 enters through f8 only).
        a00, a01, a10, a11 = self.A
        (m00, m01, m10, m11), (d00, d01, d10, d11) = self.frame(gamma)
        qx, qy = self.P2[..., 0] - x32[e], self.P2[..., 1] - f2[e]
        turn_x, turn_y = d00[e] * qx + d01[e] * qy, d10[e] * qx + d11[e] * qy  # dR/dγ
        t1x, t1y = a00 + a01 * s1, a10 + a11 * s1
        t2x, t2y = m00 + m01 * s2, m10 + m11 * s2
        dR = ((t1x[e] + turn_x * g23[e], t1y[e] + turn_y * g23[e]),
              (-t2x[e] + turn_x * g32[e], -t2y[e] + turn_y * g32[e]))
        kt = Px + w * Pv
        N3 = (1.0 + s1 * s1) ** 1.5
        dnx, dny = -(a00 + a01 * s1) * k1 / N3, -(a10 + a11 * s1) * k1 / N3  # dn/dx23
        wx, wy = self.P2[..., 0] - self.p22[:, None, 0], self.P2[..., 1] - self.p22[:, None, 1]
        dax, day = d00[e] * wx + d01[e] * wy, d10[e] * wx + d11[e] * wy  # d arm / dγ
        cx8, cy8 = x32 - self.p22[:, 0], f2 - self.p22[:, 1]
        dbx, dby = d00 * cx8 + d01 * cy8, d10 * cx8 + d11 * cy8  # d(M (c2 − p22))/dγ
        J = np.empty((*lead, 3, 3))
        g = np.empty((*lead, self.m, 2))
        for col, ((dRx, dRy), dgam) in enumerate(zip(dR, (g23, g32), strict=True)):
            if self.component:
                dx = np.concatenate([ux * dRx, uy * dRy], axis=-1)
                dP = kt * dx
                dfx, dfy = -ux * dP[..., :n], -uy * dP[..., n:]
            else:
                along = ex * dRx + ey * dRy
                dx = self.kappa * along
                dP = kt * dx
                dfx = -self.kappa * (dP * ex + P / L * (dRx - ex * along))
                dfy = -self.kappa * (dP * ey + P / L * (dRy - ey * along))
            g[..., col] = dx
            df8x, df8y = (F8 * dnx, F8 * dny) if col == 0 else (0.0, 0.0)
            dbx_c = dbx * dgam + (0.0 if col == 0 else t2x)
            dby_c = dby * dgam + (0.0 if col == 0 else t2y)
            J[..., 0, col] = _total(dfx) + df8x
            J[..., 1, col] = _total(dfy) + df8y
            J[..., 2, col] = (_total(_cross(dax, day, fx, fy)) * dgam + _total(_cross(ax, ay, dfx, dfy))
                              + _cross(dbx_c, dby_c, f8x, f8y) + _cross(bx, by, df8x, df8y))
        J[..., 0, 2], J[..., 1, 2] = normal
        J[..., 2, 2] = _cross(bx, by, normal[0], normal[1])
        return r, parts, J, g

    def complex_step_jacobian(self, q, loads, w, x_prev, v0) -> np.ndarray:
        """``∂r/∂q`` (B, 3, 3) by the complex step, to check :meth:`evaluate`'s analytic one."""
        h = 1e-30
        r, _, _, _ = self.evaluate(q[None] + 1j * h * np.eye(3)[:, None, :], loads, w, x_prev, v0, jacobian=False)
        return np.moveaxis(r.imag / h, 0, -1)


@dataclass
class BatchHistory:
    """The solutions of B load histories of one batch.

    Arrays are ``(B, K)`` over K load rows unless noted; rows at and after a case's failing
    step are NaN.

    Attributes
    ----------
    x23, y23, x32, y32, gamma, F8 : ndarray
    C : ndarray, shape (B, K, 2)
        Contact point, inertial.
    f : ndarray, shape (B, K, n, 2)
        Element forces on C7.
    f8 : ndarray, shape (B, K, 2)
    x, P : ndarray, shape (B, K, m)
        Law deflections and forces per channel.
    damping_min_eig : ndarray
        Smallest eigenvalue of the damping matrix on (x23, x32) (MODEL.md §9).
    iterations : ndarray of int
    converged : ndarray of bool
    failure : list of (str or None)
        Per case: why it stopped (its preparation error, or the failing step and reason).
    """

    model: BatchModel
    t: np.ndarray
    loads: np.ndarray
    x23: np.ndarray
    y23: np.ndarray
    x32: np.ndarray
    y32: np.ndarray
    gamma: np.ndarray
    F8: np.ndarray
    C: np.ndarray
    f: np.ndarray
    f8: np.ndarray
    x: np.ndarray
    P: np.ndarray
    damping_min_eig: np.ndarray
    iterations: np.ndarray
    converged: np.ndarray
    failure: list

    def table(self) -> dict[str, np.ndarray]:
        """Every case as result-CSV columns (MODEL.md §11 names; the main quantities), (B, K) each."""
        mdl, n = self.model, self.model.n
        fx, fy = self.f[..., 0], self.f[..., 1]
        f8x, f8y = self.f8[..., 0], self.f8[..., 1]
        P1 = mdl.P1[:, None]  # (B, 1, n, 2)
        cx, cy = self.C[..., 0], self.C[..., 1]
        cols = {"t": np.broadcast_to(self.t, self.gamma.shape), "F13": self.loads[..., 0], "F23": self.loads[..., 1],
                "M3": self.loads[..., 2], "x23": self.x23, "y23": self.y23, "x32": self.x32, "y32": self.y32,
                "gamma": self.gamma, "gamma_deg": np.degrees(self.gamma), "F8": self.F8,
                "F12": fx.sum(-1) + f8x, "F22": fy.sum(-1) + f8y,
                "M2": _cross(P1[..., 0], P1[..., 1], fx, fy).sum(-1) + _cross(cx, cy, f8x, f8y), "C_x": cx, "C_y": cy}
        for i, e in enumerate(mdl.joint.elements):
            if mdl.component:
                cols[f"del{e.id}_x"], cols[f"del{e.id}_y"] = self.x[..., i], self.x[..., n + i]
                cols[f"P{e.id}_x"], cols[f"P{e.id}_y"] = self.P[..., i], self.P[..., n + i]
            else:
                cols[f"del{e.id}"], cols[f"P{e.id}"] = self.x[..., i], self.P[..., i]
            cols[f"f{e.id}_x"], cols[f"f{e.id}_y"] = fx[..., i], fy[..., i]
            cols[f"f{e.id}_mag"] = np.hypot(fx[..., i], fy[..., i])
        cols["f8_x"], cols["f8_y"] = f8x, f8y
        above = self.x > mdl.hi[:, None]
        off = above if mdl.law.slack else above | (self.x < mdl.lo[:, None])
        cols["n_branch_viol"] = np.where(np.isnan(self.x).any(-1), np.nan, off.sum(-1))
        cols["facet_tension"] = np.where(np.isnan(self.F8), np.nan, self.F8 < 0.0)
        cols["damping_min_eig"] = self.damping_min_eig
        cols["iterations"] = self.iterations.astype(float)
        cols["converged"] = self.converged.astype(float)
        return cols

    def columns(self, b: int) -> dict[str, np.ndarray]:
        """Case ``b``'s columns of :meth:`table`, shape (K,) each."""
        return {k: v[b] for k, v in self.table().items()}


def _relative(delta, q, scale):
    """Largest relative size of a correction of ``q`` per case (B,) (:mod:`.full`'s measure)."""
    rel = np.abs(delta) / (np.abs(q) + scale)
    return np.maximum(np.maximum(rel[:, 0], rel[:, 1]), rel[:, 2])


def _inf_norm(r):
    """max |r| over the three residual rows (B,), infinite where one is not finite."""
    norm = np.maximum(np.maximum(np.abs(r[:, 0]), np.abs(r[:, 1])), np.abs(r[:, 2]))
    return np.where(np.isfinite(norm), norm, np.inf)


def _min_eig(g, cv):
    """Smallest eigenvalue of the damping matrix ``Σ_i cv_i g_i g_iᵀ`` (B, 2, 2) (:mod:`.hazard`)."""
    g0, g1 = g[..., 0], g[..., 1]
    a, b, c = _total(cv * g0 * g0), _total(cv * g0 * g1), _total(cv * g1 * g1)
    return 0.5 * (a + c) - np.hypot(0.5 * (a - c), b)


def _newton(model: BatchModel, q, loads, w, x_prev, v0, active):
    """Damped Newton on the cases in ``active``; returns q, state, converged, iterations, reasons."""
    B = model.B
    r, parts, J, g = model.evaluate(q, loads, w, x_prev, v0)
    rn = _inf_norm(r)
    done = ~active
    converged = np.zeros(B, dtype=bool)
    iterations = np.zeros(B, dtype=int)
    reason = np.array([""] * B, dtype=object)
    for _ in range(MAX_ITERATIONS):
        bad = ~done & ~np.isfinite(rn)
        reason[bad], done = "non-finite residual", done | bad
        if done.all():
            break
        Js = np.where(done[:, None, None] | ~np.isfinite(J), np.eye(3), J)
        singular = ~done & (np.abs(np.linalg.det(Js)) == 0.0)
        reason[singular], done = "singular Jacobian", done | singular
        Js[singular] = np.eye(3)
        delta = np.where(done[:, None], 0.0, np.linalg.solve(Js, -r[..., None])[..., 0])
        small = _relative(delta, q, model.scale) < STEP_TOL
        # Converged: max|residual| below its tolerance and the Newton correction below the step
        # tolerance (the correction is not taken: it changes nothing at the solver's tolerance).
        now = ~done & small & (rn < RESIDUAL_TOL)
        converged |= now
        done = done | now
        if done.all():
            break
        delta[done] = 0.0
        lam = np.where(done, 0.0, 1.0)
        while True:
            trial = q + lam[:, None] * delta
            r_t, parts_t, J_t, g_t = model.evaluate(trial, loads, w, x_prev, v0)
            rn_t = _inf_norm(r_t)
            # A correction below the step tolerance is taken whatever the residual's rounding does.
            ok = done | small | (rn_t <= (1.0 - 1e-4 * lam) * rn) | (rn_t <= 1e-3 * RESIDUAL_TOL)
            if ok.all():
                break
            lam = np.where(ok, lam, 0.5 * lam)
            stuck = ~ok & (lam < MIN_DAMPING)
            if stuck.any():
                reason[stuck] = "line search failed: max|residual| could not be reduced along the Newton direction"
                done = done | stuck
                lam[stuck] = 0.0
        iterations += ~done
        q, r, J, parts, g, rn = trial, r_t, J_t, parts_t, g_t, rn_t
    reason[~done] = f"no convergence in {MAX_ITERATIONS} iterations"
    return q, parts, g, converged & active, iterations, reason


def solve_batch(model: BatchModel, t, loads) -> BatchHistory:
    """Solve the load histories of every case of ``model`` (row 0 = the static initial state).

    Parameters
    ----------
    model : BatchModel
    t : array_like, shape (K,)
        Load times, shared by the cases.
    loads : array_like, shape (B, K, 3)
        ``(F13, F23, M3)`` per case and row.
    """
    t = np.asarray(t, dtype=float)
    loads = np.asarray(loads, dtype=float)
    B, K, m, n = model.B, len(t), model.m, model.n

    def nan(*shape):
        return np.full((B, K, *shape), np.nan)

    out = {k: nan() for k in ("x23", "y23", "x32", "y32", "gamma", "F8", "damping_min_eig")}
    C, f, f8, X, P = nan(2), nan(n, 2), nan(2), nan(m), nan(m)
    iterations = np.zeros((B, K), dtype=int)
    converged = np.zeros((B, K), dtype=bool)
    failure = list(model.errors)
    active = np.array([e is None for e in failure])
    xs: list[np.ndarray] = []
    qs: list[np.ndarray] = []
    for k in range(K):
        step = velocity_input(model.joint, (B, m), t, k, xs, loads[:, k])
        guess = extrapolated_guess(model.q0, qs, t[:k + 1])
        q, parts, g, ok, its, reason = _newton(model, guess, loads[:, k], step.w, step.x_prev, step.v0, active)
        retry = active & ~ok
        if retry.any() and len(qs) >= 2:  # the extrapolation misled: start from the last state
            q2, parts2, g2, ok2, its2, reason2 = _newton(model, qs[-1], loads[:, k], step.w, step.x_prev,
                                                         step.v0, retry)
            pick = retry
            q = np.where(pick[:, None], q2, q)
            parts = {key: (tuple(np.where(_bcast(pick, a), a2, a) for a, a2 in zip(v, parts2[key], strict=True))
                           if isinstance(v, tuple) else np.where(_bcast(pick, v), parts2[key], v))
                     for key, v in parts.items()}
            g = np.where(pick[:, None, None], g2, g)
            ok, its, reason = ok | ok2, np.where(pick, its + its2, its), np.where(pick, reason2, reason)
        for b in np.flatnonzero(active & ~ok):
            failure[b] = f"load step {k} (t = {t[k]:.6g}) did not converge: {reason[b]}"
        iterations[:, k] = np.where(active, its, 0)
        active = active & ok
        converged[:, k] = active
        sel = active
        for key, value in (("x23", q[:, 0]), ("x32", q[:, 1]), ("F8", q[:, 2]), ("y23", parts["f1"]),
                           ("y32", parts["f2"]), ("gamma", parts["gamma"]),
                           ("damping_min_eig", _min_eig(g, parts["dP_dv"]))):
            out[key][sel, k] = value[sel]
        C[sel, k] = np.stack(parts["C"], axis=-1)[sel]
        f[sel, k] = np.stack(parts["f"], axis=-1)[sel]
        f8[sel, k] = np.stack(parts["f8"], axis=-1)[sel]
        X[sel, k], P[sel, k] = parts["x"][sel], parts["P"][sel]
        xs.append(np.where(active[:, None], parts["x"], xs[-1] if xs else parts["x"]))
        qs.append(np.where(active[:, None], q, qs[-1] if qs else q))
        if not active.any():
            break
    return BatchHistory(model, t, loads, C=C, f=f, f8=f8, x=X, P=P, iterations=iterations, converged=converged,
                        failure=failure, **out)


def _bcast(mask, array):
    """``mask`` (B,) shaped to broadcast against ``array`` (B, ...)."""
    return mask.reshape(mask.shape + (1,) * (np.ndim(array) - 1))

