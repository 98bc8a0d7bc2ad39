"""The dynamic reference of a chain: every moving vertebra with its mass and inertia (MODEL.md §17, docs/CHAIN.md).

The chain moves on the product of its levels' contact manifolds: level k's contact coordinates
``q_k = (x23_k, x32_k)`` fix vertebra k relative to vertebra k − 1 (:mod:`.kinematics`, in the level frame),
and the absolute poses compose bottom-up (docs/CHAIN.md §3). Newton–Euler for every moving vertebra k::

    m_k · a_Gk = N_k
    I_k · θ̈_k  = Mo_k − (r_Gk − O_k) × N_k

where ``N_k`` and ``Mo_k`` (about the vertebra's origin O_k) are the net force and moment of the chain's
quasi-static equilibrium rows (:meth:`.chain.ChainSystem.residual`, eqs 2.7, 2.9, 2.11 for every body) at the
current configuration without the facet forces, and the exact deflection rates. Level k's facet force F8·n acts
on vertebrae k and k − 1 only, at the contact point (the banded structure). With ``a_G = J_G q̈ + (∂J_G/∂q · q̇) q̇``
and ``θ̈ = J_θ q̈ + ...`` (the Jacobians by rigid propagation up the chain, the velocity products by the complex step)
these are 3n linear equations in the 2n accelerations and the n facet forces. Integration, start and failure
are the single joint's (:func:`.dynamic.integrate_rows`), laws through failure included (their damage states carried
exactly by :class:`~..dynamic.dynamic.DamagePeaks`, MODEL.md §18.1).

Each level's ``inertial`` (MODEL.md §11.1) gives its superior vertebra's mass properties in that vertebra's frame.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, fields

import numpy as np

from ..dynamic.dynamic import (
    DEFAULT_RTOL,
    MOTION_SCALE,
    DamagePeaks,
    FollowerInertia,
    IntegratorRecord,
    check_integrator,
    divergence_cause,
    integrate_rows,
)
from ..dynamic.facet_events import FacetEvent, FacetModes, check_facets, solve_modes
from ..dynamic.kinematics import COMPLEX_STEP, pose, real_part
from ..errors import ConvergenceError, InputError
from ..joint.inertial import Inertial, c7_size
from ..joint.joint import frame_matrix
from ..quasistatic.step import SolveRecord, StepInput
from .chain import ChainSystem
from .chain_description import Chain
from .chain_history import ChainHistory, ChainStep, chain_columns, solve_chain_history, write_chain_csv
from .chain_loads import ChainLoads
from .chain_model import F8, OX, OY, THETA, X23, X32, ChainModel

_TURN = np.array([[0.0, -1.0], [1.0, 0.0]])


def _cross(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


@dataclass(frozen=True)
class ChainPose:
    """Every moving vertebra's pose at relative coordinates q (n, 2), and the Jacobians.

    ``origin`` (n, 2), ``theta`` (n,): origins and angles, inertial. ``G`` (n, 2): mass centres. ``J_O``, ``J_G``
    (n, 2, 2n), ``J_theta`` (n, 2n): their Jacobians with respect to the flattened q. ``levels``: each level's
    :class:`~.kinematics.Pose` in its level frame (element points, load point, mass centre, origin).
    ``contact``, ``normal`` (n, 2): each level's contact point and T1-side facet normal, inertial."""

    origin: np.ndarray
    theta: np.ndarray
    G: np.ndarray
    J_O: np.ndarray
    J_G: np.ndarray
    J_theta: np.ndarray
    levels: list
    contact: np.ndarray
    normal: np.ndarray


class ChainDynamics:
    """Newton–Euler equations of a chain's moving vertebrae (module docstring).

    Parameters
    ----------
    model : ChainModel
    inertials : list of Inertial
        Per level, its superior vertebra's mass properties (its frame).
    unilateral : bool
        Facets that open (:mod:`.facet_events`): three coordinates per level ``(x23, x32, h)``, the mode of each
        level in ``open``; otherwise two, every facet closed.
    followers : list of FollowerInertia, optional
        Per level, the engine's facet follower as a part of the model (MODEL.md §17.2): welded to the level's
        superior vertebra, its joints' armature on the level's coordinates (the gap's too, unilateral).
    """

    def __init__(self, model: ChainModel, inertials: list[Inertial], unilateral: bool = False,
                 followers: list[FollowerInertia] | None = None):
        if followers is not None and len(followers) != model.n:
            raise InputError("followers", "one per level", followers)
        self.followers = followers
        self.model, self.inertials = model, inertials
        self.system = ChainSystem(model)
        self.n = model.n
        self.coords = 3 if unilateral else 2
        self.open = np.zeros(self.n, dtype=bool)
        self.n_accel = self.coords * self.n
        self.h_cols = [self.coords * k + 2 for k in range(self.n)] if unilateral else []
        self.f8_cols = [self.n_accel + k for k in range(self.n)] if unilateral else []
        self.points = [np.vstack([m.P2, m.p22, inertial.com, np.zeros(2)])
                       for m, inertial in zip(model.models, inertials, strict=True)]
        self.mass = np.array([i.mass for i in inertials])
        self.inertia = np.array([i.inertia for i in inertials])
        self.size = max(c7_size(np.vstack([m.P2, m.p22]))[1] for m in model.models)

    def chain_pose(self, q) -> ChainPose:
        """Poses and Jacobians at relative coordinates ``q`` (n, c), real or complex."""
        model, n, c = self.model, self.n, self.coords
        dtype = np.result_type(q, float)
        origins = np.zeros((n, 2), dtype=dtype)
        theta = np.zeros(n, dtype=dtype)
        G = np.zeros((n, 2), dtype=dtype)
        J_O = np.zeros((n, 2, c * n), dtype=dtype)
        J_G = np.zeros((n, 2, c * n), dtype=dtype)
        J_theta = np.zeros((n, c * n), dtype=dtype)
        levels = []
        contact = np.zeros((n, 2), dtype=dtype)
        normal = np.zeros((n, 2), dtype=dtype)
        below_O, below_theta = np.zeros(2), 0.0
        for k, m in enumerate(model.models):
            p = pose(m, q[k], self.points[k])
            levels.append(p)
            turn = below_theta + model.eta[k]
            place = frame_matrix(turn, 0.0, "exact")
            origin = below_O + frame_matrix(below_theta, 0.0, "exact") @ model.rho[k]
            origins[k] = origin + place @ p.r[-1]
            G[k] = origin + place @ p.r[-2]
            contact[k], normal[k] = origin + place @ p.C, place @ p.normal
            theta[k] = turn + m.alpha + p.gamma
            if k:  # vertebra k rides rigidly on vertebra k − 1 for the coordinates of the levels below
                for X, J in ((origins[k], J_O), (G[k], J_G)):
                    J[k, :, :c * k] = (J_O[k - 1, :, :c * k]
                                       + np.outer(_TURN @ (X - origins[k - 1]), J_theta[k - 1, :c * k]))
                J_theta[k, :c * k] = J_theta[k - 1, :c * k]
            J_O[k, :, c * k:c * k + c] = place @ p.J[-1]
            J_G[k, :, c * k:c * k + c] = place @ p.J[-2]
            J_theta[k, c * k:c * k + c] = p.dgamma
            below_O, below_theta = origins[k], theta[k]
        return ChainPose(origins, theta, G, J_O, J_G, J_theta, levels, contact, normal)

    def absolute(self, cp: ChainPose, q, F8s) -> np.ndarray:
        """The chain solver's unknowns (n, 6) (:mod:`.chain`) of a configuration and facet forces."""
        out = np.empty((self.n, 6))
        out[:, OX], out[:, OY] = cp.origin[:, 0].real, cp.origin[:, 1].real
        out[:, THETA] = cp.theta.real
        out[:, X23], out[:, X32] = np.real(q[:, 0]), np.real(q[:, 1])
        out[:, F8] = F8s
        return out

    def channel_rates(self, cp: ChainPose, qd) -> np.ndarray:
        """The exact rates of every law channel (the chain's channel order), level-frame deflections."""
        return self._channels(cp, qd)[1]

    def _channels(self, cp: ChainPose, qd) -> tuple[np.ndarray, np.ndarray]:
        """Every law channel's deflection and its exact rate (the chain's channel order, :mod:`.chain`'s
        deflections: ``u (R − I)`` per component, or ``κ (L − L0)`` axially)."""
        model = self.model
        R, Rdot = [], []
        for k, (m, p) in enumerate(zip(model.models, cp.levels, strict=True)):
            R.append(p.r[:m.n] - m.P1)
            Rdot.append(p.J[:m.n] @ qd[k])
        R, Rdot = np.vstack(R), np.vstack(Rdot)
        c, a = model.channels.comp, model.channels.axial  # each element in its own model
        d = R[c] - model.I[c]
        L = np.hypot(R[a, 0], R[a, 1])
        return (np.concatenate([model.u[c, 0] * d[:, 0], model.u[c, 1] * d[:, 1], model.kappa[a] * (L - model.L0[a])]),
                np.concatenate([model.u[c, 0] * Rdot[c, 0], model.u[c, 1] * Rdot[c, 1],
                                model.kappa[a] * np.einsum("ij,ij->i", R[a], Rdot[a]) / L]))

    def deflections(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Every law channel's deflection and exact rate at state ``y = (q, q̇)`` (flattened; what
        :class:`~..dynamic.dynamic.DamagePeaks` reads)."""
        n, c = self.n, self.coords
        q, qd = y[:c * n].reshape(n, c), y[c * n:2 * c * n].reshape(n, c)
        return self._channels(self.chain_pose(q), qd)

    def moving(self, y: np.ndarray) -> tuple[ChainPose, ChainPose, np.ndarray]:
        """At state ``y = (q, q̇)`` (flattened): the pose, the pose shifted by i·ε·q̇ (its imaginary parts carry
        the Jacobians' velocity products) and the exact law channel rates."""
        n, c = self.n, self.coords
        q, qd = y[:c * n].reshape(n, c), y[c * n:2 * c * n]
        shifted = self.chain_pose(q + 1j * COMPLEX_STEP * qd.reshape(n, c))  # its real part is the pose at q
        cp = ChainPose(**{f.name: getattr(shifted, f.name).real for f in fields(ChainPose) if f.name != "levels"},
                       levels=[real_part(p) for p in shifted.levels])
        return cp, shifted, self.channel_rates(cp, qd.reshape(n, c))

    def equations(self, y: np.ndarray, loads, moving=None) -> tuple[np.ndarray, np.ndarray]:
        """The 3n Newton–Euler rows ``a @ (q̈, F8) = b`` at state ``y`` under ``loads`` (n, 3) (module docstring);
        ``moving``: :meth:`moving` of ``y`` if already computed. Unilateral: every level's gap acceleration is a
        column too (3n × 4n; :mod:`.facet_events` picks the columns of the modes)."""
        n, c = self.n, self.coords
        q, qd = y[:c * n].reshape(n, c), y[c * n:2 * c * n]
        cp, shifted, v = moving or self.moving(y)
        step = StepInput(np.asarray(loads).reshape(n, 3), 0.0, np.zeros_like(v), v)
        base = self.system.residual(self.absolute(cp, q, np.zeros(n)), step)[0][:, 3:]
        columns = np.zeros((n, 3, n))  # the net wrench on vertebra k (moment about its origin) of a unit F8 of level l
        normal, contact = cp.normal.real, cp.contact.real
        origins = cp.origin.real
        for level in range(n):  # + n at the contact on the superior vertebra, − n on the inferior one (fixed for 0)
            columns[level, :2, level] = normal[level]
            columns[level, 2, level] = _cross(contact[level] - origins[level], normal[level])
            if level:
                columns[level - 1, :2, level] = -normal[level]
                columns[level - 1, 2, level] = -_cross(contact[level] - origins[level - 1], normal[level])
        bias_G = np.einsum("kcj,j->kc", shifted.J_G.imag / COMPLEX_STEP, qd)
        bias_theta = (shifted.J_theta.imag / COMPLEX_STEP) @ qd
        arm = cp.G - cp.origin
        a = np.zeros((3 * n, c * n + n))
        b = np.empty(3 * n)
        for k in range(n):
            rows = slice(3 * k, 3 * k + 3)
            a[3 * k:3 * k + 2, :c * n] = self.mass[k] * cp.J_G[k]
            a[3 * k + 2, :c * n] = self.inertia[k] * cp.J_theta[k]
            moment = columns[k, 2] - _cross(arm[k][None, :], columns[k, :2].T)
            a[rows, c * n:] = -np.vstack([columns[k, :2], moment])
            b[3 * k:3 * k + 2] = base[k, :2] - self.mass[k] * bias_G[k]
            b[3 * k + 2] = base[k, 2] - _cross(arm[k], base[k, :2]) - self.inertia[k] * bias_theta[k]
        return a, b

    def equations_full(self, _t: float, y: np.ndarray, loads) -> tuple[np.ndarray, np.ndarray]:
        """The rows :class:`.facet_events.FacetModes` solves: :meth:`equations`, or with the followers
        :meth:`lagrange`'s."""
        if self.followers is None:
            return self.equations(y, loads)
        moving = self.moving(y)
        return self.lagrange(y, *self.equations(y, loads, moving), moving)[:2]

    def instant(self, y: np.ndarray, loads) -> tuple[np.ndarray, np.ndarray, ChainPose, np.ndarray]:
        """``(q̈, F8, pose, channel rates)`` at state ``y = (q, q̇)`` (flattened) under ``loads`` (n, 3), the levels'
        facets in their modes ``open``."""
        moving = self.moving(y)
        a, b = self.equations(y, loads, moving)
        if self.followers is None:
            sol = solve_modes(a, b, self.h_cols, self.f8_cols, self.open)
            return sol[:self.n_accel], sol[self.n_accel:], moving[0], moving[2]
        K, rhs, applied, bias_G = self.lagrange(y, a, b, moving)
        qdd = solve_modes(K, rhs, self.h_cols, self.f8_cols, self.open)[:self.n_accel]
        return qdd, self._weld_forces(moving[0], qdd, applied, bias_G), moving[0], moving[2]

    def lagrange(self, y: np.ndarray, a: np.ndarray, b: np.ndarray,
                 moving) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Lagrange's equations with the followers (MODEL.md §17.2), ``K q̈ − Σ_l e_h,l F8_l = rhs``: the vertebrae,
        each carrying its level's follower, and the followers' armatures (``K`` over the c·n coordinates); unilateral,
        each level's facet force has the column ``−e_h`` (its virtual work ``F8·δh``), bilateral none. Returns
        ``(K with those columns, rhs, N, a_G's velocity products)`` (``N`` (n, 2): every vertebra's net force without
        the facets, from the Newton–Euler rows ``a``, ``b`` of :meth:`equations`)."""
        n, c = self.n, self.coords
        cp, shifted, _ = moving
        q, qd = y[:c * n].reshape(n, c), y[c * n:].reshape(n, c)
        bias_G = np.einsum("kcj,j->kc", shifted.J_G.imag / COMPLEX_STEP, y[c * n:])
        bias_theta = (shifted.J_theta.imag / COMPLEX_STEP) @ y[c * n:]
        K = np.zeros((c * n, c * n))
        rhs = np.zeros(c * n)
        applied = np.empty((n, 2))
        for k, f in enumerate(self.followers):
            applied[k] = b[3 * k:3 * k + 2] + self.mass[k] * bias_G[k]  # N_k
            moment = b[3 * k + 2] + self.inertia[k] * bias_theta[k]  # about G_k
            mass, inertia = self.mass[k] + f.mass, self.inertia[k] + f.inertia
            K += mass * cp.J_G[k].T @ cp.J_G[k] + inertia * np.outer(cp.J_theta[k], cp.J_theta[k])
            rhs += cp.J_G[k].T @ (applied[k] - mass * bias_G[k]) + cp.J_theta[k] * (moment - inertia * bias_theta[k])
            mu, velocity_terms = f.generalised(self.model.models[k].joint, q[k], qd[k])
            K[c * k:c * k + c, c * k:c * k + c] += np.diag(mu)
            rhs[c * k:c * k + c] -= velocity_terms
        if self.h_cols:
            K = np.column_stack([K, -np.eye(c * n)[:, self.h_cols]])
        return K, rhs, applied, bias_G

    def _weld_forces(self, cp: ChainPose, qdd: np.ndarray, applied: np.ndarray, bias_G: np.ndarray) -> np.ndarray:
        """Level k's F8 with the followers: the normal component of the force its follower exerts on vertebra k,
        top-down ``W_k = m_k a_Gk − N_k + m_f,k+1 a_G,k+1 + W_k+1`` (follower k + 1 hangs on vertebra k by its
        joints)."""
        accel = np.einsum("kcj,j->kc", cp.J_G, qdd) + bias_G
        F8 = np.empty(self.n)
        above = np.zeros(2)  # what the follower of the level above takes from vertebra k: m_f a_G + W
        for k in range(self.n - 1, -1, -1):
            weld = self.mass[k] * accel[k] - applied[k] + above
            F8[k] = cp.normal[k] @ weld
            above = self.followers[k].mass * accel[k] + weld
        return F8

    def rhs(self, _t: float, y: np.ndarray, loads) -> np.ndarray:
        return np.concatenate([y[self.n_accel:], self.instant(y, loads)[0]])


@dataclass
class ChainDynamicHistory(ChainHistory):
    """A chain's dynamic solution: :class:`~.chain_history.ChainHistory` with the vertebrae's velocities and the
    integrator's record per row."""

    method: str = "Radau"
    rtol: float = DEFAULT_RTOL
    velocities: list[np.ndarray] = field(default_factory=list)
    integrator: list[IntegratorRecord] = field(default_factory=list)
    facets: str = "bilateral"
    open: list[np.ndarray] = field(default_factory=list)
    """Per row, every level's facet mode (True: open; unilateral runs)."""
    events: list[FacetEvent] = field(default_factory=list)
    """Every opening and closing (unilateral runs, :mod:`.facet_events`)."""

    @property
    def columns(self) -> dict[str, np.ndarray]:
        cols = chain_columns(self)
        V = np.array(self.velocities).reshape(len(self.velocities), self.model.n, 5)
        for k in range(self.model.n):
            for i, name in enumerate(("x_dot", "y_dot", "theta_dot")):
                cols[f"V{k + 1}.{name}"] = V[:, k, i]
            cols[f"L{k + 1}.x23_dot"], cols[f"L{k + 1}.x32_dot"] = V[:, k, 3], V[:, k, 4]
            if self.facets == "unilateral":
                cols[f"L{k + 1}.facet_open"] = np.array([float(o[k]) for o in self.open])
        for name in ("steps", "nfev", "njev", "nlu"):
            cols[f"ode_{name}"] = np.array([getattr(r, name) for r in self.integrator], dtype=float)
        return cols

    def write_csv(self, path) -> None:
        """Write the result CSV completely or not at all."""
        write_chain_csv(path, self.model.chain, self.columns, self.failure,
                        f"mjjoint dynamic reference (chain, {self.method}, rtol {self.rtol:g})",
                        f"velocity {self.model.chain.physics.law_form}",
                        ("start at rest in the static equilibrium of row 0; loads linear between rows",))


def solve_chain_dynamic(chain: Chain, loads: ChainLoads, *, method: str = "Radau", rtol: float = DEFAULT_RTOL,
                        model: ChainModel | None = None, progress=None, facets: str = "bilateral",
                        followers: list[FollowerInertia] | None = None) -> ChainDynamicHistory:
    """Integrate every moving vertebra's Newton–Euler equations over the load history (module docstring).

    Parameters
    ----------
    chain : Chain
        Every level with an ``inertial`` (its superior vertebra's mass properties).
    loads : ChainLoads
        Row 0 is the start (at rest in the chain's static equilibrium); linear in time between rows.
    method, rtol
        As :func:`.dynamic.solve_dynamic`.
    model : ChainModel, optional
    progress : callable, optional
    facets : {"bilateral", "unilateral"}
        Unilateral: a level's facets open where F8 would pull and close, inelastically, where they meet
        (:mod:`.facet_events`); every level starts closed.
    followers : list of FollowerInertia, optional
        Per level, the engine's facet follower as a part of the model (MODEL.md §17.2), with either facets.

    Returns
    -------
    ChainDynamicHistory
        The rows reached; ``failure`` says where and why a run stopped.
    """
    check_facets(facets)
    for k, level in enumerate(chain.levels):
        if level.inertial is None:
            raise InputError(f"levels[{k}].inertial", "the superior vertebra's mass properties {mass, inertia, com} "
                             "for a dynamic run (MODEL.md §11.1)", None)
    check_integrator(method, rtol)
    model = model or ChainModel(chain, loads.row(0))
    dynamics = ChainDynamics(model, [level.inertial for level in chain.levels], facets == "unilateral", followers)
    modes = FacetModes(dynamics) if facets == "unilateral" else None
    n, c = model.n, dynamics.coords
    history = ChainDynamicHistory(model, loads, method=method, rtol=rtol, facets=facets)
    begin = time.perf_counter()
    static = solve_chain_history(chain, ChainLoads(loads.t[:1], loads.values[:1], loads.units), model=model)
    if static.failure is not None:
        raise ConvergenceError(0, float(loads.t[0]), f"no static equilibrium at row 0: {static.failure.reason}")
    q0 = static.steps[0].q
    q = np.zeros((n, c))
    q[:, :2] = q0[:, [X23, X32]]
    y = np.concatenate([q.ravel(), np.zeros(c * n)])
    interval = float(np.min(np.diff(loads.t))) if len(loads) > 1 else 1.0
    motion = MOTION_SCALE * dynamics.size
    atol = rtol * np.concatenate([np.full(c * n, motion), np.full(c * n, motion / interval)])

    def on_row(k: int, y_row: np.ndarray, record: IntegratorRecord, wall: float) -> None:
        row = loads.row(k)
        _, F8s, cp, v = dynamics.instant(y_row, row)
        q = y_row[:c * n].reshape(n, c)
        step = StepInput(np.asarray(row).reshape(n, 3), 0.0, np.zeros_like(v), v)
        absolute = dynamics.absolute(cp, q, F8s)
        parts = dynamics.system.residual(absolute, step)[1]
        history.steps.append(ChainStep(absolute, parts, SolveRecord(True, record.message, record.steps), wall))
        qd = y_row[c * n:]
        velocity = np.column_stack([np.einsum("kcj,j->kc", cp.J_O, qd),
                                    cp.J_theta @ qd, qd.reshape(n, c)[:, :2]])
        history.velocities.append(velocity)
        history.integrator.append(record)
        history.open.append(dynamics.open.copy())

    on_row_0 = IntegratorRecord(message="start")
    on_row(0, y, on_row_0, time.perf_counter() - begin)
    if progress is not None:
        progress(1)
    damage = None
    if model.law.failing:  # the damage state from the start at rest (MODEL.md §18.1), carried exactly
        model.law.reset_damage()
        damage = DamagePeaks(dynamics)
        damage.commit(y)
    history.failure = integrate_rows(dynamics.rhs, y, loads.t, loads.values, rotation=lambda yy: float(
        dynamics.chain_pose(yy[:c * n].reshape(n, c)).theta[-1]), what="the top vertebra's rotation",
        cause=divergence_cause(chain.physics), method=method, rtol=rtol, atol=atol, on_row=on_row, progress=progress,
        modes=modes, damage=damage)
    history.events = modes.events if modes is not None else []
    return history

