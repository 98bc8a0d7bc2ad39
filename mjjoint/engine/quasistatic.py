"""Quasi-static runs from MuJoCo's own forces and constraints (MODEL.md §9).

Per load step k the unknowns are the free joint positions q and the multipliers λ
of the facet constraints; the residual is

    qfrc_passive(q) + qfrc_actuator(q) + Q_load(q, t_k) + Jᵀ(q) λ = 0,   c(q) = 0,

with ``c`` MuJoCo's equality-constraint positions (``efc_pos``) and, in contact mode,
the facet limit ``g(q) ≥ 0`` of each level's contact-gap tendon (:func:`mjjoint.scene.facets.contact_gap`:
the circles' ``facet_gap``, a follower's ``facet_normal_gap`` = h, exact on the curves), active while it carries
compression (λ ≥ 0). The element velocities are the backward differences of the
deflections, ``v = (x_k − x_{k−1}) / (t_k − t_{k−1})``, computed by the tissue
plugin from the previous converged deflections held in the plugin's state (:mod:`mjjoint.engine.state`).
The residual and its finite differences are evaluated in compiled code
(:mod:`mjjoint.engine.equilibrium_kernel`). Newton's method with a forward-difference Jacobian
(λ enters linearly; MuJoCo has no analytic second derivatives of these forces), coloured so
that its cost grows linearly with a chain's levels (:class:`_Problem`), its LU factors kept
across iterations and load steps while Newton contracts fast, a dense solve for a single
joint and a sparse one for a chain, and backtracking on a scaled residual norm. A step that does not
converge is solved again (:func:`_continued`): with the Jacobian at the full step's end tried beside the iterate's,
where a step stalls at an element's slack or ramp kink, then by continuation in the load. A chain is
solved whole: every level's degrees of freedom and facet at once.
Polynomial facets: when a step's contact has slid more than
:data:`mjjoint.engine.scene.TANGENT_REFIT_SHIFT` from the centre of the follower's tangent-angle
fits, they are refitted about it and the step solved again (:meth:`Scene.track_tangent_fits`), so
the kinematics stay exact however far the contact slides (the fits span ±1 mm).

With the paper's velocity form the damping matrix on the contact manifold can be
indefinite (MODEL.md §9); :func:`damping_hazard` measures it and
:func:`solve_history` reports it.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass

import mujoco
import numpy as np
import scipy.linalg
import scipy.linalg.lapack
import scipy.sparse
import scipy.sparse.linalg

from mjjoint.engine import state as tissue
from mjjoint.engine.equilibrium_kernel import EquilibriumKernel
from mjjoint.engine.results import History
from mjjoint.engine.scene import Level, Scene
from mjjoint.errors import MjjointWarning

__all__ = ["DampingHazard", "HazardWarning", "QuasiStaticResult", "damping_hazard", "solve_history"]

_FORCE_SCALE = 10.0  # N, N·m: residual weights
_LENGTH_SCALE = 1e-3  # m
_REUSE_RATE = 0.1
"""Kept Newton factors are refreshed when an iteration reduces the scaled residual by less than this."""
_DENSE_LIMIT = 64
"""Newton matrices up to this size are factorised dense (a single joint), larger ones sparse (chains)."""
CONTINUATION_HALVINGS = 6
"""Halvings of a load step's increment where Newton from the last state does not converge, even with the kinks'
Jacobians (:func:`_continued`): down to 1/64 of the step."""
TANGENT_REFITS = 3
"""Recentrings of the polynomial facets' tangent-angle fits per load step (Scene.track_tangent_fits):
one suffices unless a step slides the contact by more than the fits' half range."""


class HazardWarning(MjjointWarning):
    """The velocity term makes the damping matrix indefinite (MODEL.md §9)."""


@dataclass(frozen=True)
class DampingHazard:
    """Damping of the free motion on the facet manifold at one state.

    Attributes
    ----------
    min_eigenvalue : float
        Smallest eigenvalue of the projected damping matrix (negative: anti-damping).
    growth_rate : float
        Largest real growth rate s of ``(s C + K) v = 0`` [1/s] (0 if none grows).
    element : str
        Element whose velocity coefficient is most negative.
    deflection : float
        That element's law deflection [m].
    """

    min_eigenvalue: float
    growth_rate: float
    element: str
    deflection: float

    @property
    def hazardous(self) -> bool:
        return self.min_eigenvalue < 0.0

    def message(self, dt: float | None) -> str:
        """The hazard in one line: against the load step ``dt`` of a quasi-static run, or, with
        ``dt=None``, for a dynamic run (which grows at this rate whatever its time step)."""
        tau = 1.0 / self.growth_rate if self.growth_rate > 0 else float("inf")
        consequence = ("a dynamic run grows at this rate whatever its time step" if dt is None else
                       f"against dt = {dt * 1e3:.3g} ms the results are artefacts of the time step")
        return (f"velocity term anti-damping (MODEL.md §9): damping matrix eigenvalue "
                f"{self.min_eigenvalue:.4g}, growth rate {self.growth_rate:.4g} 1/s (time constant "
                f"{tau * 1e3:.3g} ms); element '{self.element}' at deflection {self.deflection:.4g} m; "
                f"{consequence}")


@dataclass
class QuasiStaticResult:
    """Columns of MODEL.md §11 plus the solver's log and the hazard found."""

    columns: dict[str, np.ndarray]
    hazard: DampingHazard | None
    wall_s: float


class _Factors:
    """LU factors of the weighted Newton matrix in body-pose coordinates, with the transport ``T``.

    The matrix comes as triplets; up to :data:`_DENSE_LIMIT` unknowns (a single joint, short
    chains) it is factorised dense by LAPACK, beyond (a chain: block tridiagonal in s) by SuperLU.
    """

    def __init__(self, rows: np.ndarray, cols: np.ndarray, vals: np.ndarray, size: int,
                 transport: np.ndarray | scipy.sparse.csr_matrix, weights: np.ndarray):
        self.n, self.t, self.tt, self.weights = transport.shape[0], transport, transport.T, weights
        if size <= _DENSE_LIMIT:
            matrix = np.zeros((size, size))
            matrix[rows, cols] = vals
            lu, piv, _ = scipy.linalg.lapack.dgetrf(matrix)
            self._solve = lambda rhs: scipy.linalg.lapack.dgetrs(lu, piv, rhs)[0]
        else:
            matrix = scipy.sparse.csc_matrix((vals, (rows, cols)), shape=(size, size))
            self._solve = scipy.sparse.linalg.splu(matrix).solve

    def step(self, res: np.ndarray) -> np.ndarray:
        """Newton step ``−M⁻¹ r`` in the unknowns ``(q, λ)``."""
        n = self.n
        rhs = res * self.weights
        rhs[:n] = self.tt @ rhs[:n]
        step = self._solve(-rhs)
        step[:n] = self.t @ step[:n]
        return step


class _Problem:
    """Residual and Jacobian of one load step of a scene's levels.

    Unknowns ``q``: every level's three planar degrees of freedom (and, with polynomial
    facets in equality mode, its follower's six), level by level; ``λ``: the facet
    multipliers. MuJoCo's coordinates are relative (a chain's bodies are nested), so a
    perturbation of one level moves every body above it and the Jacobian in ``q`` is
    dense. In *body* coordinates ``s`` (every moving body's absolute planar pose; the
    followers' joints, which are relative to the level frame, unchanged) a level only
    couples to its neighbours: ``δq = T δs`` with ``T`` block bidiagonal, and the
    residual ``Tᵀ r`` (each body's own equilibrium) depends on the bodies of levels
    k − 1, k, k + 1 only. The Newton matrix ``Tᵀ (∂r/∂q) T`` is therefore block
    tridiagonal, and forward differences along ``T δs`` for groups of levels three apart
    (every third level perturbed at once) give all of it from a fixed number of
    residual evaluations; for a chain it is factorised as a sparse matrix. A single joint
    is one level.

    The residual and its differences are evaluated in native code
    (:class:`mjjoint.engine.equilibrium_kernel.EquilibriumKernel`); the factors of the Newton
    matrix are kept from one Newton iteration and load step to the next while the
    iteration contracts fast enough (:data:`_REUSE_RATE`).
    """

    def __init__(self, scene: Scene):
        m, d = scene.model, scene.data
        self.scene, self.m, self.d = scene, m, d
        free, level, slot = [], [], []
        for k, lv in enumerate(scene.levels):
            dofs = list(lv.dofs) + [m.jnt_dofadr[j] for j in lv.follower]
            free += dofs
            level += [k] * len(dofs)
            slot += list(range(len(dofs)))
        self.free, self.col_level, self.col_slot = np.array(free), np.array(level), np.array(slot)
        self.n = len(free)
        self.vertebra = [np.flatnonzero((self.col_level == k) & (self.col_slot < 3)) for k in range(len(scene.levels))]
        mujoco.mj_forward(m, d)
        eq = np.flatnonzero(d.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY)
        jac = d.efc_J.reshape(d.nefc, m.nv)[eq][:, self.free]
        self.eq_rows = eq[np.abs(jac).max(axis=1) > 1e-12]  # planar: drop out-of-plane weld rows
        self.eq_level = scene.efc_levels()[self.eq_rows]
        self.contact = scene.facet == "contact"
        self.n_levels = len(scene.levels)
        levels = scene.levels
        self.kernel = EquilibriumKernel(m, d, self.free, [lv.body for lv in levels], [lv.load_site for lv in levels],
                                        self.eq_rows, [lv.gap for lv in levels], [lv.gap_side for lv in levels],
                                        [lv.gap_target for lv in levels])
        self._bodies = np.array([lv.body for lv in levels])
        self._dofs = np.array([lv.dofs for lv in levels])
        vert = np.array(self.vertebra)  # (L, 3) unknown index of each level's x, z, rot
        other = np.setdiff1d(np.arange(self.n), vert)  # follower joints: T = 1
        self._t_pattern = (np.concatenate([other, np.repeat(vert, 3, axis=1).ravel(),
                                           np.repeat(vert[1:], 3, axis=1).ravel()]),
                           np.concatenate([other, np.tile(vert, (1, 3)).ravel(), np.tile(vert[:-1], (1, 3)).ravel()]))
        self._jacp, self._jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        self._layout: dict[bytes, tuple] = {}
        self._factors: dict[bytes, _Factors] = {}

    def rows_level(self, closed: np.ndarray) -> np.ndarray:
        """Level of every constraint row (and multiplier): the equality rows, then the closed gaps."""
        return np.concatenate([self.eq_level, np.flatnonzero(closed)]) if self.contact else self.eq_level

    def evaluate(self, q: np.ndarray, loads: np.ndarray, lam: np.ndarray, closed: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
        """Residual ``[(Q + Jᵀλ)[free], c]`` and the constraint Jacobian (rows, nv) at ``q``.

        ``closed`` (contact mode): the levels whose facet gap is a constraint.
        """
        self.kernel.set_loads(loads)
        self.kernel.set_closed(closed)
        return self.kernel.residual(q, lam)

    def constraints(self, closed: np.ndarray) -> np.ndarray:
        """Jacobian (rows, nv) of the facet constraints at the current positions: the equalities, and
        in contact mode the gap limit of each ``closed`` level."""
        self.kernel.set_closed(closed)
        return self.kernel.residual(self.d.qpos[self.free], np.zeros(self.kernel.rows))[1]

    def transport(self) -> np.ndarray | scipy.sparse.csr_matrix:
        """``T = ∂q/∂s`` at the current positions (block bidiagonal; identity on follower joints).

        Dense for a single joint; sparse for a chain (its products then need no multithreaded
        BLAS, whose worker threads cost more than these small products on a loaded machine).
        """
        m, d = self.m, self.d
        blocks = np.empty((self.n_levels, 3, 3))
        for k, body in enumerate(self._bodies):
            mujoco.mj_jacBody(m, d, self._jacp, self._jacr, body)
            blocks[k] = self._jacp[0, self._dofs[k]], self._jacp[2, self._dofs[k]], self._jacr[1, self._dofs[k]]
        inv = np.linalg.inv(blocks)
        vals = [np.ones(self.n - 3 * self.n_levels), inv.ravel()]
        if self.n_levels > 1:  # the level below's body carries this one rigidly: δp_k = A δp_(k−1) with q_k fixed
            r = d.xpos[self._bodies[1:]] - d.xpos[self._bodies[:-1]]
            carry = np.zeros((self.n_levels - 1, 3, 3))
            carry[:, 0, 0] = carry[:, 1, 1] = carry[:, 2, 2] = 1.0
            carry[:, 0, 2], carry[:, 1, 2] = r[:, 2], -r[:, 0]
            vals.append(-(inv[1:] @ carry).ravel())
        rows, cols = self._t_pattern
        if self.n_levels == 1:
            t = np.zeros((self.n, self.n))
            t[rows, cols] = np.concatenate(vals)
            return t
        return scipy.sparse.csr_matrix((np.concatenate(vals), (rows, cols)), shape=(self.n, self.n))

    def _groups(self, closed: np.ndarray) -> tuple:
        """Column groups perturbed together, and where their differences go in the Newton matrix.

        Group (colour c, slot): that slot of every level k with k ≡ c (mod 3). Row r of
        level L answers to the group's column of the level in {L − 1, L, L + 1} that has
        colour c (none if that level has no such slot). Returns the membership matrix
        (G, n) and the flat (group, row, column) index triple of the matrix entries.
        """
        key = closed.tobytes()
        if key in self._layout:
            return self._layout[key]
        row_level = np.concatenate([self.col_level, self.rows_level(closed)])
        index = {(int(k), int(c)): i for i, (k, c) in enumerate(zip(self.col_level, self.col_slot, strict=True))}
        members, g_idx, r_idx, c_idx = [], [], [], []
        for colour in range(min(3, self.n_levels)):
            for slot in sorted({int(c) for k, c in index if k % 3 == colour}):
                member = np.zeros(self.n)
                member[[i for (k, c), i in index.items() if c == slot and k % 3 == colour]] = 1.0
                for r, lev in enumerate(row_level):
                    near = [k for k in (lev - 1, lev, lev + 1) if k % 3 == colour]
                    col = index.get((near[0], slot), -1) if near else -1
                    if col >= 0:
                        g_idx.append(len(members))
                        r_idx.append(r)
                        c_idx.append(col)
                members.append(member)
        self._layout[key] = (np.array(members), np.array(g_idx), np.array(r_idx), np.array(c_idx))
        return self._layout[key]

    def solve(self, q0: np.ndarray, loads: np.ndarray, lam0: np.ndarray, closed: np.ndarray, *,
              tol: float, max_iter: int, kinks: bool = False) -> tuple[np.ndarray, np.ndarray, int, float, bool]:
        """Newton's method for one load step from ``q0, lam0``: positions, multipliers, iterations, scaled residual
        and convergence.

        ``kinks``: where a fresh Jacobian's step has to be backtracked, also try the step of the Jacobian at the
        full step's end, and keep the better (:meth:`_other_side`).
        """
        n = self.n
        q, lam = q0.copy(), lam0.copy()
        key = closed.tobytes()
        weights = np.concatenate([np.full(n, 1 / _FORCE_SCALE), np.full(len(lam), 1 / _LENGTH_SCALE)])
        res, cj = self.evaluate(q, loads, lam, closed)
        factors = self._factors.get(key)  # kept from the last solve while Newton contracts fast enough
        fresh = False
        for it in range(1, max_iter + 1):
            norm0 = _inf(res * weights)
            if factors is None:
                try:
                    factors = self._factors[key] = self._factorise(q, lam, res, closed, cj, weights)
                except RuntimeError:  # an exactly singular Jacobian (e.g. loads of 1e30): this step fails
                    return q, lam, it, float(norm0), False
                fresh = True
            step = factors.step(res)
            alpha, qn, ln, rn, cjn, now = self._search(q, lam, step, loads, closed, weights, norm0)
            if kinks and fresh and alpha < 1.0:
                alpha, qn, ln, rn, cjn, now = self._other_side(q, lam, res, step, loads, closed, weights, norm0,
                                                               (alpha, qn, ln, rn, cjn, now))
            q, lam, res, cj = qn, ln, rn, cjn  # the data are left at q
            small = _inf(step[:n]) < 1e-15 + 1e-12 * _inf(q)
            if now < tol and (small or now < 1e-3 * tol or now > 0.5 * norm0):  # (last: rounding level)
                return q, lam, it, now, True
            if alpha < 1.0 or now > (1e-3 if fresh else _REUSE_RATE) * norm0:  # not fast: a fresh Jacobian next
                factors = None
        return q, lam, max_iter, _inf(res * weights), False

    def _search(self, q: np.ndarray, lam: np.ndarray, step: np.ndarray, loads: np.ndarray, closed: np.ndarray,
                weights: np.ndarray, norm0: float) -> tuple:
        """Backtracking along ``step``: halved from 1 until the scaled residual is no larger than ``norm0`` (or
        the fraction below 1e-4). Returns the fraction, the point, its residual, constraint rows and scaled norm;
        the data are left there."""
        n, alpha = self.n, 1.0
        while True:
            qn, ln = q + alpha * step[:n], lam + alpha * step[n:]
            rn, cjn = self.evaluate(qn, loads, ln, closed)
            now = _inf(rn * weights)
            if now <= norm0 or alpha < 1e-4:
                return alpha, qn, ln, rn, cjn, now
            alpha *= 0.5

    def _other_side(self, q: np.ndarray, lam: np.ndarray, res: np.ndarray, step: np.ndarray, loads: np.ndarray,
                    closed: np.ndarray, weights: np.ndarray, norm0: float, tried: tuple) -> tuple:
        """The better of ``tried`` (:meth:`_search` along the Newton step of the Jacobian at ``q``) and the search
        along the step of the Jacobian at the full step's end ``q + step``.

        Where the step crosses an element's kink (a slack point, the end of a ramp: its stiffness jumps), the
        Jacobian at ``q`` is that of the side the iterate is on, and its step, aimed at a solution beyond the
        kink, leaves the residual larger; the backtracking then closes in on the kink and stalls there. The
        Jacobian at the step's end is that of the other side (MODEL.md §9). Its factors are not kept.
        """
        n = self.n
        qe, le = q + step[:n], lam + step[n:]
        re, cje = self.evaluate(qe, loads, le, closed)
        try:
            other = self._factorise(qe, le, re, closed, cje, weights).step(res)
        except RuntimeError:
            other = None
        found = self._search(q, lam, other, loads, closed, weights, norm0) if other is not None else tried
        if found[-1] < tried[-1]:
            return found
        alpha, qn, ln = tried[:3]
        return (alpha, qn, ln, *self.evaluate(qn, loads, ln, closed), tried[-1])

    def _factorise(self, q: np.ndarray, lam: np.ndarray, res: np.ndarray, closed: np.ndarray, cj: np.ndarray,
                   weights: np.ndarray) -> _Factors:
        """Factors of the coloured forward-difference Jacobian at ``q`` (data at ``q``, residual
        ``res``), in the body-pose coordinates s, and the transport ``T = ∂q/∂s``."""
        n, h = self.n, 1e-9
        t = self.transport()
        members, g_idx, r_idx, c_idx = self._groups(closed)
        diff = self.kernel.differences(q, lam, res, h * (t @ members.T).T, h)
        diff[:, :n] = (t.T @ diff[:, :n].T).T
        ct = (t.T @ cj[:, self.free].T).T  # constraint rows in s; their columns of Tᵀ Jᵀ λ
        c_row, c_col = np.nonzero(ct)
        rows = np.concatenate([r_idx, c_col])
        cols = np.concatenate([c_idx, n + c_row])
        vals = np.concatenate([diff[g_idx, r_idx], ct[c_row, c_col]]) * weights[rows]
        return _Factors(rows, cols, vals, n + len(lam), t, weights)


def _inf(x: np.ndarray) -> float:
    """Max norm."""
    return float(np.abs(x).max())


def damping_hazard(scene: Scene, problem: _Problem | None = None,
                   closed: np.ndarray | None = None) -> DampingHazard:
    """Damping matrix of the elements on the facet manifold at the current positions.

    ``C = −∂Q/∂q̇`` and ``K = −∂Q/∂q`` (finite differences of MuJoCo's passive force
    with the plugin in dynamic mode), projected on the null space of the facet
    constraint Jacobian; MODEL.md §9. In contact mode ``closed`` says which levels' facets
    are in contact (default: all, as at the section 5.1 state).
    """
    m, d = scene.model, scene.data
    problem = problem or _Problem(scene)
    qs = tissue.quasistatic(m, d)
    saved = tissue.tissue_state(m, d).copy(), d.qvel.copy()
    qs[tissue.MODE] = 0.0
    free = problem.free
    n = len(free)
    mujoco.mj_forward(m, d)
    if closed is None:
        closed = np.ones(problem.n_levels if problem.contact else 0, dtype=bool)
    jac = problem.constraints(closed)[:, free]
    null = scipy.linalg.null_space(jac) if len(jac) else np.eye(n)
    cmat, kmat = np.zeros((n, n)), np.zeros((n, n))
    q0 = d.qpos[free].copy()
    h = 1e-7
    for k, dof in enumerate(free):
        for sign in (1.0, -1.0):
            d.qvel[:] = 0.0
            d.qvel[dof] = sign * h
            mujoco.mj_forward(m, d)
            cmat[:, k] -= sign * d.qfrc_passive[free] / (2 * h)
        d.qvel[:] = 0.0
        for sign in (1.0, -1.0):
            d.qpos[free] = q0
            d.qpos[dof] += sign * h * 1e-2
            mujoco.mj_forward(m, d)
            kmat[:, k] -= sign * (d.qfrc_passive + d.qfrc_actuator)[free] / (2 * h * 1e-2)
        d.qpos[free] = q0
    tissue.tissue_state(m, d)[:], d.qvel[:] = saved
    mujoco.mj_forward(m, d)
    cn = null.T @ (0.5 * (cmat + cmat.T)) @ null
    kn = null.T @ (0.5 * (kmat + kmat.T)) @ null
    eig = np.linalg.eigvalsh(cn)
    s = scipy.linalg.eigvals(-kn, cn)
    s = s[np.isfinite(s)]
    grow = float(max([v.real for v in s if abs(v.imag) < 1e-9 * max(1, abs(v.real)) and v.real > 0],
                     default=0.0))
    slots = tissue.slots(m, d)
    worst, where, defl = np.inf, "", 0.0
    for lv in scene.levels:
        for e, i, mdl in zip(lv.joint.elements, lv.slots, lv.models, strict=True):
            if e.law is not None:  # a law through failure has no Eq 2.1 velocity term
                continue
            now = slots[i, tissue.X_NOW]
            for x in now if mdl == "component" else now[:1]:
                c = float(lv.joint.law(e).velocity_coefficient(x)[0])
                if c < worst:
                    worst, where, defl = c, f"{lv.name}.{e.name}" if lv.name else e.name, float(x)
    return DampingHazard(float(eig.min()), grow, where, defl)


def solve_history(scene: Scene, loads: np.ndarray, *, tol: float = 1e-10, max_iter: int = 40,
                  progress=None) -> QuasiStaticResult:
    """Quasi-static equilibrium at every load row (row 0: the static initial state).

    Parameters
    ----------
    scene : Scene
        The scene (its tissue forces: the model's plugin).
    loads : ndarray, shape (m, 1 + 3 n)
        Rows ``t, F13, F23, M3`` in SI, with a triple per moving body (bottom-up) for a
        chain of n levels.
    tol : float
        Convergence bound on the scaled residual (forces / 10 N, lengths / 1 mm).
    progress : callable, optional
        Called with the number of finished steps.

    Returns
    -------
    QuasiStaticResult
        Columns with ``iterations``, ``residual_inf``, ``converged``, ``wall_s`` and
        ``facet_open`` (the number of open facets) added; the hazard at t = 0 when the
        velocity term is anti-damping (also issued as a :class:`HazardWarning`).
    """
    loads = _check_loads(loads, len(scene.levels))
    start = time.perf_counter()
    scene.reset()
    m, d = scene.model, scene.data
    problem = _Problem(scene)
    q = d.qpos[problem.free].copy()
    n_eq = len(problem.eq_rows)
    lam = np.zeros(n_eq + (problem.n_levels if problem.contact else 0))
    history = History(scene)
    hazard = None
    for k, row in enumerate(loads):
        t0 = time.perf_counter()
        qs = tissue.quasistatic(m, d)
        if k == 0:
            qs[tissue.MODE] = 0.0
        else:
            tissue.commit_damage(m, d)  # the previous step converged: its deflections enter the damage states
            slots = tissue.slots(m, d)
            slots[:, tissue.X_PREV] = slots[:, tissue.X_NOW]
            qs[tissue.MODE], qs[tissue.DT] = 1.0, row[0] - loads[k - 1, 0]
        q, lam, closed, it, res, ok = _continued(problem, q, lam, loads[max(k - 1, 0), 1:], row[1:], tol=tol,
                                                 max_iter=max_iter)
        for _ in range(TANGENT_REFITS):  # the contact slid off its tangent fits: recentre them, solve again
            if not scene.track_tangent_fits():
                break
            q, lam, closed, more, res, ok = _step(problem, q, lam, row[1:], tol=tol, max_iter=max_iter)
            it += more
        active = _active(problem, lam, closed)
        if k == 0 and scene.options.form == "x_xdot":
            problem.evaluate(q, row[1:], active, closed)
            hz = damping_hazard(scene, problem, closed)
            if hz.hazardous:
                hazard = hz
                dt = loads[1, 0] - loads[0, 0] if len(loads) > 1 else 0.0
                warnings.warn(hz.message(dt), HazardWarning, stacklevel=2)
        _, jac = problem.evaluate(q, row[1:], active, closed)
        forces = scene.constraint_forces(jac, active, problem.rows_level(closed))
        history.add(float(row[0]), row[1:], scene.states(forces), iterations=it, residual_inf=res,
                    converged=float(ok), wall_s=time.perf_counter() - t0,
                    facet_open=float(problem.contact) * float(np.sum(~closed)))
        if progress is not None:
            progress(k + 1)
    return QuasiStaticResult(history.columns(), hazard, time.perf_counter() - start)


def _active(problem: _Problem, lam: np.ndarray, closed: np.ndarray) -> np.ndarray:
    """The multipliers of the active constraint rows: the equalities, then the closed gaps."""
    n_eq = len(problem.eq_rows)
    return np.concatenate([lam[:n_eq], lam[n_eq:][closed]]) if problem.contact else lam


def _step(problem: _Problem, q: np.ndarray, lam: np.ndarray, loads: np.ndarray, *, tol: float,
          max_iter: int, kinks: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray, int, float, bool]:
    """One load step; in contact mode a facet opens when it would carry tension.

    Returns the positions, all multipliers (equalities, then one gap per level, 0 where
    open), which facets are closed, iterations, scaled residual and convergence. The
    active set starts all closed; facets in tension open and open ones that would
    penetrate close again; if the sets cycle, the all-closed solution is kept.
    """
    closed = np.ones(problem.n_levels if problem.contact else 0, dtype=bool)
    n_eq = len(problem.eq_rows)
    tried: list[np.ndarray] = []
    first = None
    total = 0
    while True:
        qn, ln, it, res, ok = problem.solve(q, loads, _active(problem, lam, closed), closed, tol=tol,
                                            max_iter=max_iter, kinks=kinks)
        total += it
        full = np.concatenate([ln[:n_eq], np.zeros(len(closed))])
        full[n_eq + np.flatnonzero(closed)] = ln[n_eq:]
        if first is None:
            first = (qn, full, closed, res, ok)
        if not problem.contact:
            return qn, full, closed, total, res, ok
        problem.evaluate(qn, loads, ln, closed)
        gaps = np.array([_gap(problem.scene, lv) for lv in problem.scene.levels])
        tension, penetrating = closed & (full[n_eq:] < 0.0), ~closed & (gaps < 0.0)
        if not (tension.any() or penetrating.any()):
            return qn, full, closed, total, res, ok
        tried.append(closed)
        closed = (closed & ~tension) | penetrating
        if any(np.array_equal(closed, c) for c in tried):  # opening would penetrate: keep the closed solution
            q1, lam1, closed1, res1, ok1 = first
            problem.evaluate(q1, loads, _active(problem, lam1, closed1), closed1)
            return q1, lam1, closed1, total, res1, ok1


def _continued(problem: _Problem, q: np.ndarray, lam: np.ndarray, before: np.ndarray, loads: np.ndarray, *,
               tol: float, max_iter: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, int, float, bool]:
    """One load step (:func:`_step`) from the last converged state ``q, lam`` at the loads ``before``; where Newton
    does not converge, the same step again with the kinks' Jacobians, then by continuation in the load (MODEL.md §9).

    Two ways Newton's method on the positions alone fails where the reference's full system converges:

    * **a kink at the solution.** An element's stiffness jumps at its slack point or the end of its ramp. Where the
      solution lies just past one, the Jacobian of the iterate's side aims beyond the kink, its step raises the
      residual, and the backtracking closes in on the kink and stalls there. Retried with ``kinks``
      (:meth:`_Problem._other_side`): a backtracked step is also tried with the Jacobian at the full step's end,
      the other side's.
    * **a step that stiffens the laws strongly** (an element leaves its slack zone or its ramp, a soft level runs
      into its discs): the tangent of the last state overshoots by far and the backtracking creeps. The load
      increment is then halved, up to :data:`CONTINUATION_HALVINGS` times: the step's equations at the
      intermediate loads (the same previous deflections and time step: only the loads move) are solved in turn
      from the last state, each solution the next one's start, the last at ``loads``.

    Either way the result solves the same equations as a direct solve; only the path differs, and a step that
    converges directly is untouched. Returns as :func:`_step`, the iterations summed; a step that fails every way
    returns the direct attempt's last iterate and residual (at ``loads``).
    """
    direct = _step(problem, q, lam, loads, tol=tol, max_iter=max_iter)
    total = direct[3]
    if direct[5]:
        return direct
    for halvings in range(CONTINUATION_HALVINGS + 1):
        if halvings and np.array_equal(before, loads):
            break
        parts, qc, lc = 2 ** halvings, q, lam
        for i in range(1, parts + 1):
            target = loads if i == parts else before + (loads - before) * (i / parts)
            qc, lc, closed, it, res, ok = _step(problem, qc, lc, target, tol=tol, max_iter=max_iter, kinks=True)
            total += it
            if not ok:
                break
        if ok:
            return qc, lc, closed, total, res, True
    qd, ld, cd, _, rd, _ = direct
    return qd, ld, cd, total, rd, False


def _gap(scene: Scene, level: Level) -> float:
    return level.facet_gap(scene.data)


def _check_loads(loads: np.ndarray, levels: int = 1) -> np.ndarray:
    arr = np.asarray(loads, dtype=float)
    width = 1 + 3 * levels
    if arr.ndim != 2 or arr.shape[1] != width or len(arr) == 0:
        raise ValueError(f"loads must have shape (m, {width}): t and F13, F23, M3 per moving body; got {arr.shape}")
    if np.any(np.diff(arr[:, 0]) <= 0) or not np.all(np.isfinite(arr)):
        raise ValueError("loads: times must strictly increase and every value be finite")
    return arr
