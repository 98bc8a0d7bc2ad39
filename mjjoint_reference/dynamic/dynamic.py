"""The dynamic reference: C7 with its mass and inertia under a load history (MODEL.md §17).

C7 moves on the contact manifold of the exact bilateral facet contact (:mod:`.kinematics`),
with two degrees of freedom ``q = (x23, x32)``. The paper's three equilibrium equations of
C7 (eqs 2.7, 2.9, 2.11) gain the inertia terms, Newton–Euler about the mass centre G::

    m · a_G = Σ_j f_j + F8 · n + (F13, F23)
    I · γ̈  = Σ_j (r_j − r_G) × f_j + (C − r_G) × F8 n + (r22 − r_G) × (F13, F23) + M3

with ``a_G = J_G q̈ + (∂J_G/∂q · q̇) q̇`` and ``γ̈ = ∇γ · q̈ + q̇ᵀ ∇²γ q̇``: three linear
equations in ``(q̈, F8)`` at every instant. The element forces are the reference's own law
(:mod:`.law`, every form, slack) at the exact deflection velocities ``ẋ = (∂x/∂q) q̇``.
The first-order system in ``y = (q, q̇)`` is integrated load row by load row by scipy's
error-controlled stiff integrators (Radau IIA of order 5, or BDF) with the loads linear in
time between rows, so that each kink of the input is a step boundary. C7 starts at rest in
the static equilibrium of row 0 (the section 5.1 state, or the explicit reference's static
solve). The exact trigonometry is required (a small-angle "rotation" is not a rotation).

A law through failure (MODEL.md §18) carries its damage state ``x_max`` through the integration exactly
(:class:`DamagePeaks`): its force is ``P(x, max(x_max, x))`` at every evaluation, and ``x_max`` is committed where
it can change, at every local maximum of the deflection above ``max(x_max, x_f)`` (a terminal event: ẋ falls
through 0 there; the integrator restarts from that state) and at the end of every load row. So ``x_max`` is the
running maximum of the computed trajectory, to the event location's tolerance, on loading and unloading alike.
"""

from __future__ import annotations

import dataclasses
import time
import warnings
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

from ..errors import ConvergenceError, InputError
from ..formats.io import Loads, write_csv_atomic
from ..joint.curves import FacetRangeError
from ..joint.inertial import Inertial, c7_size
from ..joint.joint import Joint
from ..joint.model import SolverModel
from ..quasistatic.hazard import Hazard
from ..quasistatic.history import History, StepResult, level_range_warnings, result_columns, solve_bilateral
from ..quasistatic.step import SolveRecord
from .facet_events import MAX_EVENTS, FacetEvent, FacetModes, check_facets, solve_modes
from .kinematics import COMPLEX_STEP, pose, pose_in_motion

METHODS = ("Radau", "BDF")

#: Default relative tolerance of the integrator (the issue asks for 1e-9 or tighter).
DEFAULT_RTOL = 1e-10

#: The contact coordinates move by about this fraction of C7's size (0.02 in on a 1 in joint): the scale of
#: the absolute tolerances (:func:`default_atol`).
MOTION_SCALE = 1e-2

#: A run whose rotation moves this far [rad] from its start is stopped as diverged.
ROTATION_LIMIT = 0.2

#: A frozen-state mode counts as growing when its real part exceeds this fraction of the largest |eigenvalue|.
GROWTH_TOL = 1e-7

#: A history longer than this many periods of the model's stiffest mode (:func:`stiffest_frequency` at row 0) is
#: warned about as slow, and one longer than :data:`PERIODS_LIMIT` refused. Measured on the paper's joint with C7's
#: mass (stiffest mode 616 Hz) under a two-row ramp, Radau at rtol 1e-10, on 2 shared cores: 0.1 s (62 periods)
#: 351 steps in 0.55 s wall, 0.3 s 1403 steps in 4.4 s, 1 s 16064 steps in 48 s, 3 s (1847 periods) 95238 steps in
#: 331 s: the cost per period grows with the duration (7.6, 26, 52 steps), 0.08-0.18 s of wall time per period
#: beyond 1 s. So 1e3 periods take minutes and 2e4 an hour or more.
PERIODS_WARN = 1e3
PERIODS_LIMIT = 2e4

#: How often [s of wall time] the progress callback hears of the time reached inside a load interval.
PROGRESS_INTERVAL = 0.5

#: Velocity columns added to the result table (per load row).
VELOCITY_COLUMNS = ("x23_dot", "x32_dot", "gamma_dot", "O3_x_dot", "O3_y_dot", "G_x", "G_y", "G_x_dot",
                    "G_y_dot")


def _cross(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


@dataclass(frozen=True)
class FollowerInertia:
    """The engine's facet follower as a part of the model (MODEL.md §17.2): what a MuJoCo scene with polynomial
    facets moves besides C7 (the joint file's units).

    Attributes
    ----------
    mass, inertia : float
        The follower body's mass and moment of inertia about C7's mass centre: welded to C7 with C7's mass centre,
        they add to C7's.
    slide_armature : float
        Armature of each of its four slides, ``x23, y23 = f1(x23)`` and ``x32, y32 = f2(x32)``.
    hinge_armature : float
        Armature of each of its two hinges, ``θ1 = atan f1'(x23)`` and ``θ2 = atan f2'(x32)``.
    gap_armature : float
        Armature of its gap slide ``h`` (MODEL.md §17.1, §17.3): kinetic energy only where the facets open
        (``h`` moves; unilateral facets), none on the contact manifold.
    """

    mass: float
    inertia: float
    slide_armature: float
    hinge_armature: float
    gap_armature: float = 0.0

    def generalised(self, joint: Joint, q, qd) -> tuple[np.ndarray, np.ndarray]:
        """The armatures' mass ``μ(q)`` (diagonal in ``(x23, x32)``, or ``(x23, x32, h)`` with the gap) and their
        velocity terms ``½ μ'(q) q̇²``.

        The seven joints' kinetic energy is ``½ μ1(x23) ẋ23² + ½ μ2(x32) ẋ32² + ½ a_g ḣ²`` with ``μ = a_s (1 + f'²) +
        a_h (f''/(1 + f'²))²``; Lagrange's equations give ``μ q̈ + ½ μ' q̇²``, μ' by the complex step (the gap's
        armature is constant: no velocity term)."""
        h = COMPLEX_STEP

        def mu(curve, x):
            _, s, k = curve.derivatives(x)
            return self.slide_armature * (1.0 + s * s) + self.hinge_armature * (k / (1.0 + s * s)) ** 2

        out, slope = np.empty(2), np.empty(2)
        for i, curve in enumerate((joint.t1_facet, joint.c7_facet)):
            out[i] = float(np.real(mu(curve, q[i])))
            slope[i] = float(np.imag(mu(curve, q[i] + 1j * h)) / h)
        terms = 0.5 * slope * np.asarray(qd[:2]) ** 2
        if len(q) == 3:
            return np.append(out, self.gap_armature), np.append(terms, 0.0)
        return out, terms


@dataclass(frozen=True)
class Instant:
    """Everything at one time: the pose, the element law and forces, the accelerations and F8."""

    t: float
    y: np.ndarray
    pose: object
    x: np.ndarray
    v: np.ndarray
    P: np.ndarray
    dP_dx: np.ndarray
    dP_dv: np.ndarray
    forces: np.ndarray
    F8: float
    qdd: np.ndarray


class DynamicSystem:
    """Newton–Euler equations of C7 on the contact manifold (module docstring).

    Parameters
    ----------
    model : SolverModel
        The joint and its reference vectors (``trig == "exact"``).
    inertial : Inertial
        C7's mass properties (the joint file's units).

    follower : FollowerInertia, optional
        The engine's facet follower as a part of the model (MODEL.md §17.2).
    unilateral : bool, optional
        Facets that open and close (default: the joint's ``facet_contact`` is "unilateral").

    With unilateral facets (:mod:`.facet_events`) the coordinates are ``(x23, x32, h)`` (the gap h,
    :mod:`.kinematics`), the mode in ``open``, and the three Newton–Euler rows have the columns ``(q̈ (3), F8)``
    (:meth:`equations_full`); with a follower the rows are Lagrange's equations in the coordinates, the facet force's
    column its generalised force (``F8·δh``: the gap's unit vector).
    """

    def __init__(self, model: SolverModel, inertial: Inertial, follower: FollowerInertia | None = None,
                 unilateral: bool | None = None):
        if model.joint.trig != "exact":
            raise InputError("trig", "'exact' for a dynamic run (a small-angle rotation is not a rotation)",
                             model.joint.trig)
        if not (inertial.mass > 0.0 and inertial.inertia > 0.0):
            raise InputError("inertial", "a mass and a moment of inertia > 0", inertial)
        self.model = model
        self.inertial = inertial
        n = model.n
        # C7 points: elements, load point, mass centre, frame origin O3.
        self.points = np.vstack([model.P2, model.p22, inertial.com, np.zeros(2)])
        self.i_load, self.i_com, self.i_origin = n, n + 1, n + 2
        self.size = c7_size(np.vstack([model.P2, model.p22]))[1]
        if unilateral is None:
            unilateral = model.joint.facet_contact == "unilateral"
        self.follower = follower
        self.coords = 3 if unilateral else 2
        self.n_accel = self.coords
        self.h_cols, self.f8_cols = ([2], [3]) if unilateral else ([], [])
        self.open = np.zeros(1, dtype=bool)

    def channel_rates(self, R: np.ndarray, Rdot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Law deflections and their exact rates of every channel from R and Ṙ (n, 2), each element in its own
        model (:class:`~..joint.model.Channels`' order)."""
        m = self.model
        c, a = m.channels.comp, m.channels.axial
        L = np.hypot(R[a, 0], R[a, 1])
        return (np.concatenate([(m.u[c] * (R[c] - m.I[c])).T.ravel(), m.kappa[a] * (L - m.L0[a])]),
                np.concatenate([(m.u[c] * Rdot[c]).T.ravel(), m.kappa[a] * np.einsum("ij,ij->i", R[a], Rdot[a]) / L]))

    def deflections(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Law deflections of every channel and their exact rates at ``y``."""
        m, c = self.model, self.coords
        p, _, _ = pose_in_motion(m, y[:c], y[c:], self.points)
        return self.channel_rates(p.r[:m.n] - m.P1, p.J[:m.n] @ y[c:])

    def instant(self, t: float, y: np.ndarray, loads) -> Instant:
        """Solve the three Newton–Euler equations at ``(t, y)`` under ``loads = (F13, F23, M3)`` (the facets in their
        mode ``open``)."""
        return self._equations(t, y, loads)

    def equations_full(self, t: float, y: np.ndarray, loads) -> tuple[np.ndarray, np.ndarray]:
        """The rows ``a @ (q̈, F8) = b`` at ``(t, y)``, every column (:class:`.facet_events.FacetModes`)."""
        return self._equations(t, y, loads, matrix_only=True)

    def _equations(self, t: float, y: np.ndarray, loads, matrix_only: bool = False):
        m, n, c = self.model, self.model.n, self.coords
        q, qd = y[:c], y[c:]
        p, bias, bias_gamma = pose_in_motion(m, q, qd, self.points)
        Rm = p.r[:n] - m.P1
        x, v = self.channel_rates(Rm, p.J[:n] @ qd)
        P, dP_dx, dP_dv = m.law.evaluate(x, v)
        forces = m.forces_from_law(Rm - m.I, P)
        rG = p.r[self.i_com]
        load = np.array(loads[:2])
        mass, inertia = self.inertial.mass, self.inertial.inertia
        a = np.zeros((3, c + 1))
        a[:2, :c] = mass * p.J[self.i_com]
        a[:2, c] = -p.normal
        a[2, :c] = inertia * p.dgamma
        a[2, c] = -_cross(p.C - rG, p.normal)
        b = np.empty(3)
        b[:2] = forces.sum(axis=0) + load - mass * bias[self.i_com]
        b[2] = (_cross(p.r[:n] - rG, forces).sum() + _cross(p.r[self.i_load] - rG, load) + loads[2]
                - inertia * bias_gamma)
        rows = (a, b) if self.follower is None else self._lagrange(q, qd, p, bias, bias_gamma, b)
        if matrix_only:
            return rows
        sol = solve_modes(*rows, self.h_cols, self.f8_cols, self.open)
        F8 = float(sol[c]) if self.follower is None else self._weld_force(p, bias, sol[:c], b)
        return Instant(t, y, p, x, v, P, dP_dx, dP_dv, forces, F8, sol[:c])

    def _lagrange(self, q, qd, p, bias, bias_gamma, b) -> tuple[np.ndarray, np.ndarray]:
        """The rows ``K q̈ − e_h F8 = rhs`` of C7 with the follower (MODEL.md §17.2): Lagrange's equations of C7, the
        follower welded to it and the follower's armatures (``K`` c × c); unilateral, the facet force's column
        ``−e_h`` (its virtual work ``F8·δh``), bilateral none (it does no work on the manifold)."""
        f, inertial = self.follower, self.inertial
        mass, inertia = inertial.mass + f.mass, inertial.inertia + f.inertia
        J, dgamma = p.J[self.i_com], p.dgamma
        applied = b[:2] + inertial.mass * bias[self.i_com]  # Σ f_j + the load
        moment = b[2] + inertial.inertia * bias_gamma  # about G
        mu, velocity_terms = f.generalised(self.model.joint, q, qd)
        K = mass * J.T @ J + inertia * np.outer(dgamma, dgamma) + np.diag(mu)
        rhs = J.T @ (applied - mass * bias[self.i_com]) + dgamma * (moment - inertia * bias_gamma) - velocity_terms
        if self.coords == 3:
            K = np.column_stack([K, -np.eye(3)[:, 2]])
        return K, rhs

    def _weld_force(self, p, bias, qdd, b) -> float:
        """F8 with the follower: the normal component of the force the follower exerts on C7, ``n · (m a_G − F)``
        (C7's own mass, F the element forces and the load; ``b`` C7's Newton–Euler right-hand side)."""
        m = self.inertial.mass
        applied = b[:2] + m * bias[self.i_com]
        return float(p.normal @ (m * (p.J[self.i_com] @ qdd + bias[self.i_com]) - applied))

    def rhs(self, t: float, y: np.ndarray, loads) -> np.ndarray:
        """``ẏ = (q̇, q̈)``."""
        return np.concatenate([y[self.coords:], self.instant(t, y, loads).qdd])

    def hazard(self, inst: Instant, loads) -> Hazard:
        """The velocity term's hazard at one instant (MODEL.md §9, §17).

        ``damping_min_eig``: smallest eigenvalue of the damping matrix ``Σ_i (∂P_i/∂v) g_i g_iᵀ`` on q
        (``g_i = ∂x_i/∂q``); ``growth_rate``: the largest real part of the modes of the equations
        linearised about the frozen configuration at rest (central differences); ``amplification``:
        ``exp(growth_rate · dt)`` is not defined without a step, so it is 0.
        """
        m, n = self.model, self.model.n
        J = inst.pose.J[:n]
        c, a = m.channels.comp, m.channels.axial
        R = inst.pose.r[:n][a] - m.P1[a]
        e = R / np.hypot(R[:, 0], R[:, 1])[:, None]
        g = np.concatenate([m.u[c, 0, None] * J[c, 0], m.u[c, 1, None] * J[c, 1],
                            m.kappa[a, None] * np.einsum("jc,jcq->jq", e, J[a])])
        damping = np.einsum("ci,c,cj->ij", g, inst.dP_dv, g)
        min_eig = float(np.linalg.eigvalsh(0.5 * (damping + damping.T))[0])
        c = self.coords
        rest = np.concatenate([inst.y[:c], np.zeros(c)])
        # positions: 1e-7 of C7's size; rates: the same per ms (q̈ is linear plus quadratic in q̇: exact)
        scale = self.size * 1e-7 * np.repeat([1.0, 1e3], c)
        cols = []
        for k in range(2 * c):
            e = np.zeros(2 * c)
            e[k] = scale[k]
            cols.append((self.rhs(inst.t, rest + e, loads) - self.rhs(inst.t, rest - e, loads)) / (2 * scale[k]))
        eig = np.linalg.eigvals(np.column_stack(cols))
        growth = float(eig.real.max())
        if growth <= GROWTH_TOL * float(np.abs(eig).max()):
            growth = 0.0
        return Hazard(min_eig, growth, 0.0)


@dataclass
class IntegratorRecord:
    """What the integrator did on one load interval (row k−1 to k; row 0: the static start)."""

    steps: int = 0
    nfev: int = 0
    njev: int = 0
    nlu: int = 0
    message: str = ""


@dataclass
class DynamicHistory(History):
    """A dynamic solution: :class:`~.history.History` with C7's velocities and the integrator's record.

    Attributes
    ----------
    inertial : Inertial
    method : str
    rtol, atol : float, ndarray
        The integrator's tolerances (atol per component of ``(x23, x32, ẋ23, ẋ32)``).
    velocities : list of ndarray
        Per computed row, the values of :data:`VELOCITY_COLUMNS`.
    integrator : list of IntegratorRecord
        Per computed row.
    """

    inertial: Inertial | None = None
    method: str = "Radau"
    rtol: float = DEFAULT_RTOL
    atol: np.ndarray | None = None
    velocities: list[np.ndarray] = field(default_factory=list)
    integrator: list[IntegratorRecord] = field(default_factory=list)
    events: list[FacetEvent] = field(default_factory=list)
    """Every facet opening and closing (unilateral facets, :mod:`.facet_events`)."""
    facets: str = "bilateral"
    """The facet contact integrated (:data:`.facet_events.FACET_KINDS`)."""

    @property
    def columns(self) -> dict[str, np.ndarray]:
        cols = result_columns(self)
        V = np.array(self.velocities).reshape(len(self.velocities), len(VELOCITY_COLUMNS))
        for i, name in enumerate(VELOCITY_COLUMNS):
            cols[name] = V[:, i]
        for name in ("steps", "nfev", "njev", "nlu"):
            cols[f"ode_{name}"] = np.array([getattr(r, name) for r in self.integrator], dtype=float)
        if self.facets == "unilateral":
            cols["facet_open"] = np.array([float(s.open) for s in self.steps])
        return cols

    def convergence_log(self) -> list[dict]:
        """The integrator's record of every load interval: steps, RHS and Jacobian evaluations, LU
        decompositions, its message; and the tolerances."""
        return [{"step": k, "t": float(self.loads.t[k]), "method": self.method, "rtol": self.rtol,
                 "atol": [float(a) for a in self.atol], "steps": r.steps, "nfev": r.nfev, "njev": r.njev,
                 "nlu": r.nlu, "message": r.message, "converged": st.record.converged}
                for k, (st, r) in enumerate(zip(self.steps, self.integrator, strict=True))]

    def write_csv(self, path) -> None:
        """Write the result CSV completely or not at all."""
        j, i = self.model.joint, self.inertial
        comments = [f"mjjoint dynamic reference ({self.method}, rtol {self.rtol:g}); units {j.units}",
                    f"element_model {j.element_model}, trig {j.trig}, velocity {j.law_form}, "
                    f"slack {str(j.slack).lower()}",
                    f"C7 mass {i.mass:.6g}, inertia {i.inertia:.6g}, mass centre ({i.com[0]:.6g}, {i.com[1]:.6g}) "
                    "in the C7 frame; start at rest in the static equilibrium of row 0; loads linear between rows"]
        if self.failure is not None:
            comments.append(str(self.failure))
        write_csv_atomic(path, self.columns, comments)


def _row_result(system: DynamicSystem, inst: Instant, loads, record: IntegratorRecord, wall: float
                ) -> tuple[StepResult, np.ndarray]:
    m = system.model
    p = inst.pose
    c = system.coords
    geo = m.geometry(inst.y[0], inst.y[1], float(p.gamma))
    if c == 3:  # the facets' points at the gap h apart (0 when closed)
        geo = dataclasses.replace(geo, O3=p.r[system.i_origin], r2=p.r[:m.n], R=p.r[:m.n] - m.P1,
                                  r22=p.r[system.i_load])
    z = m.state_vector(geo, inst.forces, inst.F8 * p.normal)
    qd = inst.y[c:]
    vel = p.J @ qd
    velocities = np.array([qd[0], qd[1], p.dgamma @ qd, *vel[system.i_origin], *p.r[system.i_com],
                           *vel[system.i_com]])
    law = {"x": inst.x, "P": inst.P, "dP_dx": inst.dP_dx, "dP_dv": inst.dP_dv}
    solve = SolveRecord(converged=True, reason=record.message, iterations=record.steps)
    return StepResult(z, law, solve, system.hazard(inst, loads), wall, bool(system.open[0])), velocities


def check_integrator(method: str, rtol) -> None:
    """Raise :class:`InputError` unless ``method`` is one of :data:`METHODS` and ``rtol`` in [1e-14, 1e-3]."""
    if method not in METHODS:
        raise InputError("method", f"one of {METHODS}", method)
    if not (isinstance(rtol, float | int) and 1e-14 <= rtol <= 1e-3):
        raise InputError("rtol", "a relative tolerance between 1e-14 and 1e-3", rtol)


def default_atol(model: SolverModel, loads: Loads, rtol: float) -> np.ndarray:
    """Absolute tolerances of ``(x23, x32, ẋ23, ẋ32)``: ``rtol`` × :data:`MOTION_SCALE` × C7's size, and that
    over the shortest load interval for the velocities."""
    _, size = c7_size(np.vstack([model.P2, model.p22]))
    motion = MOTION_SCALE * size
    interval = float(np.min(np.diff(loads.t))) if len(loads) > 1 else 1.0
    return rtol * np.array([motion, motion, motion / interval, motion / interval])


def solve_dynamic(joint: Joint, loads: Loads, *, inertial: Inertial | None = None, method: str = "Radau",
                  rtol: float = DEFAULT_RTOL, atol=None, start=None, model: SolverModel | None = None,
                  progress=None, follower: FollowerInertia | None = None,
                  facets: str | None = None) -> DynamicHistory:
    """Integrate C7's Newton–Euler equations over the load history (module docstring).

    Parameters
    ----------
    joint : Joint
        With ``trig == "exact"``.
    loads : Loads
        Row 0 is the start; the loads are linear in time between rows.
    inertial : Inertial, optional
        C7's mass properties; default ``joint.inertial``.
    method : {"Radau", "BDF"}
        scipy's stiff integrator.
    rtol : float
        Relative tolerance (default 1e-10).
    atol : float or array of 4, optional
        Absolute tolerance of ``(x23, x32, ẋ23, ẋ32)``; default :func:`default_atol`.
    start : array of 4, optional
        ``(x23, x32, ẋ23, ẋ32)`` at row 0 (closed facets); default: at rest in the static equilibrium of row 0.
    model : SolverModel, optional
        A prepared model of ``joint`` for row 0.
    progress : callable, optional
        Called with the number of finished rows.
    follower : FollowerInertia, optional
        The engine's facet follower as a part of the model (MODEL.md §17.2), with either facets.
    facets : {"bilateral", "unilateral"}, optional
        Unilateral: the facets open where F8 would pull and close, inelastically, where they meet (MODEL.md §17.1),
        with the velocity term on or off; default the joint's ``facet_contact``.

    Returns
    -------
    DynamicHistory
        One row per load row reached; a failure (the integrator stopped, C7 left a facet curve,
        or its rotation diverged) is ``history.failure`` (at which row and time, and why), and
        the rows computed before it are kept.

    Raises
    ------
    InputError
        If the joint has no mass properties, is small-angle, or the method or tolerances are wrong.
    """
    inertial = inertial or joint.inertial
    if inertial is None:
        raise InputError("inertial", "C7's mass properties {mass, inertia, com} for a dynamic run "
                         "(MODEL.md §11.1); a joint without them is massless", None)
    check_integrator(method, rtol)
    model = model or SolverModel(joint, loads.row(0))
    if facets is not None:
        check_facets(facets)
    system = DynamicSystem(model, inertial, follower, None if facets is None else facets == "unilateral")
    atol = default_atol(model, loads, rtol) if atol is None else np.broadcast_to(np.asarray(atol, float), (4,))
    history = DynamicHistory(model, loads, f"dynamic-{method}", inertial=inertial, method=method, rtol=rtol,
                             atol=atol, facets="unilateral" if system.coords == 3 else "bilateral")
    begin = time.perf_counter()
    if start is None:
        static = solve_bilateral(joint, Loads(loads.t[:1], loads.F13[:1], loads.F23[:1], loads.M3[:1]), model=model)
        if static.failure is not None:
            raise ConvergenceError(0, float(loads.t[0]), f"no static equilibrium at row 0: {static.failure.reason}")
        z = static.steps[0].z
        y = np.array([z[model.layout.X23], z[model.layout.X32], 0.0, 0.0])
    else:
        y = np.asarray(start, dtype=float).reshape(4)
    damage = None
    if model.law.failing:  # the damage state from C7's start at rest (MODEL.md §18)
        model.law.reset_damage()
        damage = DamagePeaks(system)
        y_start = y if system.coords == 2 else np.insert(y, [2, 4], 0.0)
        damage.commit(y_start)
    modes = None
    if system.coords == 3:  # the gap and its rate (0: closed at the start), its tolerances the coordinates'
        y, atol = np.insert(y, [2, 4], 0.0), np.insert(atol, [2, 4], atol[[0, 2]])
        modes = FacetModes(system)
    record = IntegratorRecord(message="start")
    step, vel = _row_result(system, system.instant(float(loads.t[0]), y, loads.row(0)), loads.row(0), record,
                            time.perf_counter() - begin)
    history.steps.append(step)
    history.velocities.append(vel)
    history.integrator.append(record)
    if progress is not None:
        progress(1)
    def on_row(k: int, y_row: np.ndarray, record: IntegratorRecord, wall: float) -> None:
        row = loads.row(k)
        step, vel = _row_result(system, system.instant(float(loads.t[k]), y_row, row), row, record, wall)
        history.steps.append(step)
        history.velocities.append(vel)
        history.integrator.append(record)

    def rotation(yy: np.ndarray) -> float:
        return float(pose(model, yy[:2], system.points[:0]).gamma)

    history.failure = integrate_rows(system.rhs, y, loads.t, np.array([loads.row(k) for k in range(len(loads))]),
                                     rotation=rotation, what="C7's rotation", cause=divergence_cause(joint),
                                     method=method, rtol=rtol, atol=atol, on_row=on_row, progress=progress,
                                     modes=modes, damage=damage)
    history.events = modes.events if modes is not None else []
    history.warnings = dynamic_warnings(history)
    return history


class DamagePeaks:
    """The damage states of a joint's laws through failure carried through the integrator (module docstring).

    Parameters
    ----------
    system : DynamicSystem or ChainDynamics
        Its model's law set holds the states (:meth:`.law.LawSet.commit`); its ``deflections(y)`` gives every law
        channel's deflection and rate at a state (a single joint's or a chain's, :mod:`..chain.chain_dynamic`).
    """

    def __init__(self, system):
        self.system = system
        self.law = system.model.law

    def event_functions(self) -> list:
        """Per failure channel, a terminal event at a local maximum of its deflection above ``max(x_max, x_f)``:
        ``max(ẋ · 1 s, threshold − x)`` falls through 0 only where ẋ does while ``x`` is above the threshold."""
        events = []
        for c in self.law.failing:
            threshold = max(float(self.law.x_max[c]), self.law.failure[c].failure_deflection)

            def peak(_time, yy, c=c, threshold=threshold):
                x, v = self.system.deflections(yy)
                return max(float(v[c]), threshold - float(x[c]))

            peak.terminal, peak.direction = True, -1
            events.append(peak)
        return events

    def commit(self, y: np.ndarray) -> None:
        """The state ``y``'s deflections enter the damage states."""
        self.law.commit(self.system.deflections(y)[0])


def integrate_rows(rhs, y: np.ndarray, t: np.ndarray, rows: np.ndarray, *, rotation, what: str, cause: str,
                   method: str, rtol: float, atol, on_row, progress=None, modes: FacetModes | None = None,
                   damage: DamagePeaks | None = None) -> ConvergenceError | None:
    """Integrate ``ẏ = rhs(t, y, loads)`` from ``t[0]`` row by row, the loads linear in time between ``rows``.

    Each load interval is one ``solve_ivp`` call, so every kink of the input is a step boundary.

    Parameters
    ----------
    rhs : callable
        ``rhs(t, y, loads) -> ẏ``.
    y : ndarray
        The state at ``t[0]``.
    t, rows : ndarray
        The load rows' times and loads (shape (m, ...)).
    rotation : callable
        ``rotation(y)``: the angle whose departure from its start by more than :data:`ROTATION_LIMIT` stops the
        run as diverged (``what`` names it in the message, ``cause`` adds a likely cause).
    method, rtol, atol
        As :func:`solve_dynamic`.
    on_row : callable
        ``on_row(k, y, record, wall_s)`` at every row ``k ≥ 1`` reached.
    progress : callable, optional
        Called with the number of rows done, with a fraction of the row under way every
        :data:`PROGRESS_INTERVAL` s of wall time inside a long interval.
    modes : FacetModes, optional
        Facets that open and close (:mod:`.facet_events`): their events stop the integrator, which restarts from the
        switched state (the rows' records sum the stretches).
    damage : DamagePeaks, optional
        Laws through failure: their peaks stop the integrator, which commits the damage states and restarts from
        the same state; every row's end state is committed too.

    Returns
    -------
    ConvergenceError or None
        Where and why the run stopped: the integrator failed, a facet curve was left, or the motion diverged.

    Raises
    ------
    InputError
        If the history is longer than :data:`PERIODS_LIMIT` periods of the stiffest mode (:func:`check_duration`).
    """
    check_duration(rhs, y, t, rows)
    start = rotation(y)
    told = [time.perf_counter(), 1.0]  # when progress last heard, and what: rows done
    for k in range(1, len(t)):
        begin = time.perf_counter()
        t0, t1 = float(t[k - 1]), float(t[k])
        a, b = rows[k - 1], rows[k]
        reached = [t0]

        def fun(time_, yy, a=a, b=b, t0=t0, t1=t1, reached=reached, k=k):
            reached[0] = time_
            done = k + min(max((time_ - t0) / (t1 - t0), 0.0), 1.0)  # rows done: a fraction of row k
            if progress is not None and done > told[1] and time.perf_counter() - told[0] > PROGRESS_INTERVAL:
                told[:] = time.perf_counter(), done
                progress(done)
            return rhs(time_, yy, a + (time_ - t0) / (t1 - t0) * (b - a))

        def diverged(_time, yy):
            return ROTATION_LIMIT - abs(rotation(yy) - start)

        def loads_at(time_, a=a, b=b, t0=t0, t1=t1):
            return a + (time_ - t0) / (t1 - t0) * (b - a)

        diverged.terminal = True
        record, t_from = IntegratorRecord(), t0
        for _ in range(MAX_EVENTS + 1):  # one solve_ivp per stretch between facet events and damage peaks
            facet_events = modes.event_functions(loads_at) if modes is not None else []
            events = [diverged] + facet_events + (damage.event_functions() if damage is not None else [])
            try:
                sol = solve_ivp(fun, (t_from, t1), y, method=method, rtol=rtol, atol=atol, events=events)
            except (FacetRangeError, np.linalg.LinAlgError, FloatingPointError) as exc:
                return ConvergenceError(k, reached[0], f"the integrator stopped at t = {reached[0]:.9g}: {exc}")
            record = IntegratorRecord(record.steps + len(sol.t) - 1, record.nfev + sol.nfev, record.njev + sol.njev,
                                      record.nlu + sol.nlu, sol.message)
            if sol.status == 1 and sol.t_events[0].size:
                when = float(sol.t_events[0][0])
                return ConvergenceError(k, when, f"{what} moved more than {ROTATION_LIMIT} rad from its start by "
                                                 f"t = {when:.9g}: the motion diverged{cause}")
            if sol.status != 1:
                break
            fired = min((i for i in range(1, len(events)) if sol.t_events[i].size),
                        key=lambda i: sol.t_events[i][0])
            t_from = float(sol.t_events[fired][0])
            if fired > len(facet_events):  # a damage peak: committed, the motion goes on from the same state
                y = sol.y_events[fired][0]
                damage.commit(y)
            else:
                y = modes.switch(t_from, sol.y_events[fired][0], loads_at(t_from), fired - 1)
            if t_from >= t1:  # the event ends the interval
                break
        else:
            return ConvergenceError(k, t_from, f"more than {MAX_EVENTS} facet openings and closings between "
                                               f"t = {t0:.9g} and {t1:.9g} (chattering)")
        if sol.status == 0:
            y = sol.y[:, -1]
        if sol.status not in (0, 1) or not np.all(np.isfinite(y)):
            return ConvergenceError(k, float(sol.t[-1]), f"{method} failed at t = {sol.t[-1]:.9g}: {sol.message}")
        if damage is not None:
            damage.commit(y)
        on_row(k, y, record, time.perf_counter() - begin)
        if progress is not None:
            progress(k + 1)
    return None


def stiffest_frequency(rhs, t0: float, y: np.ndarray, row: np.ndarray) -> float:
    """The largest |eigenvalue| / 2π [Hz] of the linearised ``ẏ = rhs(t, y, loads)`` at ``(t0, y, row)``: the
    frequency of the model's stiffest (fastest) mode, from a central-difference Jacobian."""
    y = np.asarray(y, dtype=float)
    jac = np.empty((y.size, y.size))
    for i in range(y.size):
        h = 1e-7 * max(abs(y[i]), 1e-3)
        e = np.zeros_like(y)
        e[i] = h
        jac[:, i] = (rhs(t0, y + e, row) - rhs(t0, y - e, row)) / (2.0 * h)
    return float(np.max(np.abs(np.linalg.eigvals(jac)))) / (2.0 * np.pi)


def check_duration(rhs, y: np.ndarray, t: np.ndarray, rows: np.ndarray) -> float:
    """How many periods of the stiffest mode (:func:`stiffest_frequency` at row 0) the history lasts; a warning
    above :data:`PERIODS_WARN` (slow: minutes), an :class:`InputError` above :data:`PERIODS_LIMIT` (an hour or
    more).

    Raises
    ------
    InputError
        Naming the loads' time column, the longest duration allowed and the one given.
    """
    duration = float(t[-1] - t[0]) if len(t) > 1 else 0.0
    if duration <= 0.0:
        return 0.0
    frequency = stiffest_frequency(rhs, float(t[0]), y, rows[0])
    periods = duration * frequency
    mode = f"the model's stiffest mode ({frequency:.4g} Hz at row 0)"
    if periods > PERIODS_LIMIT:
        raise InputError("t", f"a dynamic history of at most {PERIODS_LIMIT:g} periods of {mode}, i.e. at most "
                              f"{PERIODS_LIMIT / frequency:.4g} s (this one is {periods:.3g} periods; on the paper's "
                              "joint each costs 0.08 s of wall time or more: hours); use the quasi-static solver "
                              "for slow loading", f"{duration:g} s")
    if periods > PERIODS_WARN:
        warnings.warn(f"dynamic history of {duration:g} s = {periods:.3g} periods of {mode}: expect a long run "
                      f"(minutes per {PERIODS_WARN:g} periods on the paper's joint)", RuntimeWarning,
                      stacklevel=4)
    return periods


def divergence_cause(joint: Joint) -> str:
    if joint.law_form == "x_xdot":
        return " (the paper's velocity form x·ẋ is anti-damping where a deflection is negative, MODEL.md §9)"
    return ""


def dynamic_warnings(history: DynamicHistory) -> list[str]:
    """Departures from the model's range (:func:`~.history.level_range_warnings`) and the velocity
    term's hazard: an indefinite damping matrix and growing modes, once each."""
    model = history.model
    lay = model.layout
    steps = history.steps
    t = np.asarray(history.loads.t, dtype=float)[:len(steps)]
    x = np.array([np.asarray(st.law["x"]) for st in steps]).reshape(len(steps), -1)
    out = level_range_warnings(model, t, x, np.array([st.z[lay.F8] for st in steps]),
                               np.array([st.z[lay.GAMMA] for st in steps]))
    damping = [k for k, st in enumerate(steps) if st.hazard.damping_min_eig < 0.0]
    if damping:
        k = damping[0]
        worst = int(np.argmin(steps[k].law["dP_dv"]))
        out.append(f"t = {t[k]:.6g} s: damping matrix indefinite (smallest eigenvalue "
                   f"{steps[k].hazard.damping_min_eig:.4g}); {model.law.names[worst]} has damping coefficient "
                   f"{steps[k].law['dP_dv'][worst]:.4g} (velocity form {model.joint.law_form}, MODEL.md §9) "
                   f"(at {len(damping)} of {len(steps)} rows)")
    growing = [k for k, st in enumerate(steps) if st.hazard.growth_rate > 0.0]
    if growing:
        k = growing[0]
        rate = steps[k].hazard.growth_rate
        out.append(f"t = {t[k]:.6g} s: the dynamic equations have a growing mode, rate {rate:.4g} /s "
                   f"(time constant {1.0 / rate:.3g} s) (at {len(growing)} of {len(steps)} rows)")
    return out


__all__ = ["DEFAULT_RTOL", "METHODS", "PERIODS_LIMIT", "PERIODS_WARN", "DamagePeaks", "DynamicHistory",
           "DynamicSystem", "FollowerInertia", "IntegratorRecord", "check_duration", "check_integrator", "default_atol",
           "dynamic_warnings", "integrate_rows", "solve_dynamic", "stiffest_frequency"]
