"""The dynamic reference of a head–neck chain with T1 driven by a pulse (docs/CHAIN.md §8.1).

The chain's moving vertebrae (:mod:`.chain_dynamic`, ``q = (x23_k, x32_k)`` per level), the head on the top
vertebra's hinge (:mod:`.head`, its rotation ψ) and T1 moving as the pulse prescribes (:mod:`.pulse`: its origin
``p(t)``, its angle ``φ(t)``). Everything is written in the axes of the moving T1 (the chain's inertial frame of
the quasi-static model, x2 posterior, y2 superior), where a body point at ``x`` with velocity ``ẋ`` relative to T1
feels, per unit mass, gravity and the inertial forces of T1's motion::

    f(x, ẋ) = Rᵀ(φ) (g − p̈) − 2 φ̇ S ẋ − φ̈ S x + φ̇² x,      S = [[0, −1], [1, 0]]

and every body's angular acceleration is its relative one plus φ̈. Newton–Euler for every moving vertebra k (mass
m_k, moment I_k about its mass centre G_k) and the head (m_h, I_h, mass centre G_h)::

    m_k G̈_k = N_k + F8 terms + m_k f(G_k, Ġ_k) [− H on the top vertebra]
    I_k θ̈_k = M_Gk + F8 terms − I_k φ̈        [+ (L − G_top) × (−H) − M_h on the top vertebra]
    m_h G̈_h = H + m_h f(G_h, Ġ_h)
    I_h (θ̈_top + ψ̈) = M_h + (L − G_h) × H − I_h φ̈

``N_k, M_Gk``: the chain's element forces (:meth:`.chain_dynamic.ChainDynamics.equations`); L: the top vertebra's
load point, the hinge; H: the hinge's force on the head; ``M_h = M(ψ, ψ̇)`` the hinge's moment (:class:`.head.Head`,
preload included). The head's mass centre is ``G_h = L + R(θ_top + ψ) c`` with c its offset in the top vertebra's
frame, so ``G̈_h = J q̈ + S R(θ_top + ψ) c ψ̈ + (velocity products)`` exactly. The 2n + 1 accelerations, the n facet
forces and H are 3n + 3 linear equations at every instant. T1's motion is prescribed kinematically (no reaction
on it); gravity acts on every body.

The start: at rest in the static equilibrium under gravity with T1 held (Newton's method on ``q, ψ`` with the
accelerations as the residual; where it does not converge, a continuation from home: the residual less ``(1 − s)``
times its value at home, solved from s = 0 to 1 in increments of 1/4, halved where one fails), from the chain's
section 5.1 state under the head's static wrench (weight and its moment about the hinge) on the top vertebra, the
row-0 loads that define the chain's reference vectors; at rest relative to T1, which turns at the rate of the
pulse's spline at 0.
Then scipy's Radau (or BDF) per pulse interval (:func:`.dynamic.integrate_rows`). The outputs are those of the
engine's impact run at the pulse's rows, in SI with MuJoCo's axes (X anterior, Z superior, rotations about +Y,
flexion positive); row 0 is that start, before the pulse acts (T1's accelerations zero there, as in the engine's
row 0), every later row under the pulse.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from ..chain.chain_description import Chain, parse_chain
from ..chain.chain_dynamic import ChainDynamics
from ..chain.chain_history import ChainHistory, ChainStep, chain_columns
from ..chain.chain_loads import ChainLoads
from ..chain.chain_model import ChainModel
from ..dynamic.dynamic import (
    DEFAULT_RTOL,
    MOTION_SCALE,
    IntegratorRecord,
    check_integrator,
    divergence_cause,
    integrate_rows,
)
from ..dynamic.facet_events import FacetEvent, FacetModes, check_facets, solve_modes
from ..dynamic.kinematics import COMPLEX_STEP
from ..errors import ConvergenceError, InputError
from ..formats.io import load_description, write_csv_atomic
from ..formats.pulse import Pulse
from ..joint.inertial import Inertial
from ..joint.joint import frame_matrix
from ..quasistatic.step import SolveRecord, StepInput
from .base_motion import BaseMotion, rows_until
from .head import GRAVITY, Head, parse_head
from .muscles import DelayLine, MuscleSet, parse_muscles

__all__ = ["UNIT_SCALES", "HeadNeck", "HeadNeckDynamics", "HeadNeckHistory", "load_head_neck", "parse_head_neck",
           "solve_head_neck"]

#: Per unit system of a description: metres per length unit, newtons per force unit (1 lb = 4.4482216152605 N
#: exactly, 1 in = 0.0254 m); the time unit is the second in both.
UNIT_SCALES = {"N-m-s": (1.0, 1.0), "lb-in-s": (0.0254, 4.4482216152605)}

_S = np.array([[0.0, -1.0], [1.0, 0.0]])

#: Newton's method of the static start: its largest number of iterations, and the step (relative to the chain's
#: size for q, in rad for ψ) below which it has converged.
STATIC_ITERATIONS, STATIC_STEP_TOL = 100, 1e-13
#: The largest Newton step of the static start (relative to the chain's size for q, in rad for ψ): a longer one is
#: shortened to it (from home the physiological neck's first steps would leave the facets' arcs).
STATIC_MAX_STEP = 0.05
#: Halvings of a static-start Newton step at most, until the residual's 2-norm falls (backtracking; from home the
#: muscled neck's first stage took 187 capped steps without, 76 with).
STATIC_HALVINGS = 6
#: The static start's continuation from home (:meth:`HeadNeckDynamics._continued`): its first increment of s, and how
#: often an increment that fails may be halved (the muscled neck with its P.L.L.s on their laws through failure:
#: Newton from home stalls at the first stage of its start path, and at s = 1 from 3/4, 7/8 and 15/16).
STATIC_CONTINUATION_STEP, STATIC_CONTINUATION_HALVINGS = 0.25, 5
#: Iterations without a new lowest residual after which the static start's Newton's method gives up (stalled): the
#: continuation takes over instead of spending the rest of :data:`STATIC_ITERATIONS` (the muscled neck's first stage:
#: 100 iterations at a residual of ≈ 36 m/s² before).
STATIC_STALL = 10


def _cross(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


@dataclass(frozen=True)
class HeadNeck:
    """A validated head–neck description: the chain, the head (SI) and what it says of the vertebrae's masses.

    Attributes
    ----------
    chain : Chain
    head : Head
    vertebrae : tuple of dict
        The moving vertebrae's objects (``mass_kg``, ``inertia_kg_m2``, ``com_m``, SI, where given).
    element_names : tuple of tuple of str
        Per level, its elements' names (``f{id}`` where a name is not given).
    """

    chain: Chain
    head: Head
    vertebrae: tuple[dict, ...]
    element_names: tuple[tuple[str, ...], ...]
    muscles: MuscleSet | None = None
    """The neck's muscles (:mod:`.muscles`), None without."""

    @property
    def length(self) -> float:
        return UNIT_SCALES[self.chain.units][0]

    @property
    def force(self) -> float:
        return UNIT_SCALES[self.chain.units][1]

    def loads0(self) -> np.ndarray:
        """Row-0 loads (n, 3), the chain's units: the static wrench of the head (and C1, where it is a body) on the
        top vertebra at its load point, ``(0, −m_h g, a m_h g)`` for a lumped hinge (the reference vectors' state,
        docs/CHAIN.md §8)."""
        head, atlas = self.head, self.head.upper_neck.atlas
        if atlas is None:
            mass, moment = head.mass, head.com[0] * head.mass
        else:  # the head on the C0-C1 joint, C1 on the load point: both weights and their moments about it
            mass = head.mass + atlas.mass
            moment = head.mass * (atlas.c0c1[0] + head.com[0]) + atlas.mass * atlas.com[0]
        out = np.zeros((self.chain.n_levels, 3))
        out[-1] = (0.0, -mass * GRAVITY / self.force, moment * GRAVITY / (self.force * self.length))
        return out


def parse_head_neck(obj) -> HeadNeck:
    """Validate a head–neck description: ``eddy-chain/1`` with a ``head`` (docs/CHAIN.md §2, §8).

    Raises
    ------
    InputError
        Naming the field: the chain's fields, ``head.<field>``, ``units`` outside :data:`UNIT_SCALES`.
    """
    chain = parse_chain(obj)
    if chain.units not in UNIT_SCALES:
        raise InputError("units", f"one of {tuple(UNIT_SCALES)} for a head-neck run (its head is SI)", chain.units)
    if "head" not in obj:
        raise InputError("head", "the head on the top vertebra {mass_kg, inertia_kg_m2, com_m, upper_neck} "
                         "(docs/CHAIN.md §8)", None)
    head = parse_head(obj["head"])
    vertebrae = tuple(v if isinstance(v, dict) else {"name": v} for v in obj["vertebrae"][1:])
    names = tuple(tuple(str(e.get("name", f"f{e.get('id')}")) for e in level.get("elements", []))
                  for level in obj["levels"])
    bodies = (*chain.vertebrae, *(("C1",) if head.upper_neck.atlas is not None else ()), "head")
    muscles = parse_muscles(obj["muscles"], bodies) if "muscles" in obj else None
    return HeadNeck(chain, head, vertebrae, names, muscles)


def load_head_neck(source) -> HeadNeck:
    """A :class:`HeadNeck` from a JSON file or a parsed object (errors name the file)."""
    return load_description(source, parse_head_neck, "head-neck chain JSON")


def level_inertials(head_neck: HeadNeck, model: ChainModel) -> list[Inertial]:
    """Every moving vertebra's planar mass properties in its own frame, the chain's units.

    A level's ``inertial`` (MODEL.md §11.1) where given; otherwise the vertebra's ``mass_kg``, the Y moment of
    ``inertia_kg_m2`` and ``com_m``, the (anterior, superior) offset of the mass centre from the centre of the
    level's disc (the mean of its compression elements' attachments at the x-ray state; of all elements where
    there is none) in the level frame, converted here.

    Raises
    ------
    InputError
        ``vertebrae[i].mass_kg`` (…) when neither is given.
    """
    length, force = head_neck.length, head_neck.force
    out = []
    for k, (joint, entry) in enumerate(zip(head_neck.chain.levels, head_neck.vertebrae, strict=True)):
        if joint.inertial is not None:
            out.append(joint.inertial)
            continue
        for key in ("mass_kg", "inertia_kg_m2", "com_m"):
            if key not in entry:
                raise InputError(f"vertebrae[{k + 1}].{key}", "the moving vertebra's mass properties (mass_kg, "
                                 "inertia_kg_m2, com_m; or its level's 'inertial') for a dynamic run", None)
        m = model.models[k]
        geo = m.geometry(joint.x23_0, joint.x32_0, joint.gamma_0)
        turn = frame_matrix(joint.alpha + joint.gamma_0, 0.0, "exact")
        disc = [e for e in joint.elements if e.kappa < 0] or list(joint.elements)
        points = [np.array(e.t1_point) for e in disc] + [geo.O3 + turn @ np.array(e.c7_point) for e in disc]
        anterior, superior = (float(v) / length for v in entry["com_m"])
        centre = np.mean(points, axis=0) + np.array([-anterior, superior])
        out.append(Inertial(float(entry["mass_kg"]) * length / force,
                            float(entry["inertia_kg_m2"][1]) / (force * length),
                            tuple(turn.T @ (centre - geo.O3))))
    return out


@dataclass(frozen=True)
class Base:
    """T1's motion at one instant, chain units: origin acceleration (T1's resting axes), angle, rate, acceleration."""

    accel: np.ndarray
    angle: float = 0.0
    rate: float = 0.0
    angular: float = 0.0


HELD = Base(np.zeros(2))


@dataclass(frozen=True)
class Instant:
    """Everything at one instant (chain units, T1's axes): accelerations, facet forces, the neck's force and moment
    (about its hinge) on the head (the hinge's, and the muscles' on the head where there are muscles)."""

    qdd: np.ndarray
    psidd: np.ndarray
    F8: np.ndarray
    H: np.ndarray
    moment: float
    loads: np.ndarray
    pose: object
    rates: np.ndarray
    head_G: np.ndarray
    head_v: np.ndarray
    head_a: np.ndarray
    hinge: np.ndarray
    hinge_v: np.ndarray
    hinge_a: np.ndarray
    theta_dd: float


class HeadNeckDynamics:
    """The head–neck equations (module docstring) in the chain's units.

    Parameters
    ----------
    head_neck : HeadNeck
    model : ChainModel
        Its chain prepared under :meth:`HeadNeck.loads0`.
    unilateral : bool
        Facets that open (:mod:`.facet_events`): the chain's three coordinates per level, the modes in
        ``chain.open``; the columns are ``(q̈ (c n), ψ̈, F8 (n), H (2))``.
    """

    def __init__(self, head_neck: HeadNeck, model: ChainModel, unilateral: bool = False):
        self.head_neck, self.model = head_neck, model
        self.chain = ChainDynamics(model, level_inertials(head_neck, model), unilateral)
        self.n = n = model.n
        c = self.chain.coords
        head = head_neck.head
        self.k = k = len(head.upper_neck.laws)  # the bodies above the top vertebra: the head, or C1 and the head
        self.n_accel = c * n + k
        self.h_cols = [c * i + 2 for i in range(n)] if unilateral else []
        self.f8_cols = [c * n + k + i for i in range(n)] if unilateral else []
        length, force = head_neck.length, head_neck.force
        self.gravity = np.array([0.0, -GRAVITY / length])
        # the rest axes of the bodies above are the top level's frame: the top vertebra's turned back by alpha + gamma_0
        top = head_neck.chain.levels[-1]
        self.rest_turn = turn = top.alpha + top.gamma_0
        back = frame_matrix(-turn, 0.0, "exact")

        def offset(v) -> np.ndarray:  # (anterior, superior) [m] -> the top vertebra's frame at home, chain units
            return back @ (np.array([-v[0], v[1]]) / length)

        atlas = head.upper_neck.atlas
        bodies = [] if atlas is None else [(atlas.mass, atlas.inertia, offset(atlas.com), offset(atlas.c0c1))]
        bodies.append((head.mass, head.inertia, offset(head.com), None))
        self.masses = np.array([b[0] for b in bodies]) * length / force
        self.inertias = np.array([b[1] for b in bodies]) / (force * length)
        self.coms = [b[2] for b in bodies]
        """Each body's mass centre from its hinge, in its frame (bottom-up: C1, then the head)."""
        self.next_hinges = [b[3] for b in bodies]
        """Each body's hinge of the body above it, from its own hinge (None for the head)."""
        self.head_mass, self.head_inertia, self.head_com = self.masses[-1], self.inertias[-1], self.coms[-1]
        self.hinge_point = np.asarray(model.p22[-1], dtype=float)  # top vertebra's load point, its frame
        self.load_points = np.asarray(model.p22, dtype=float)
        self.moment_unit = force * length
        self.size = self.chain.size
        self.muscles = head_neck.muscles
        self.n_act = 0 if self.muscles is None else len(self.muscles.muscles)
        """Muscle activations at the end of the state, after the velocities."""
        self.ctrl = np.zeros(self.n_act) if self.muscles is None else self.muscles.baseline.copy()
        """The muscles' controls, held over an output interval (set between rows)."""
        self.rest_activation = self.ctrl.copy()
        """Every muscle's activation in :meth:`embed` (the static start's)."""
        self.preload_share = 1.0 if self.muscles is None else 0.0
        """The share of their preloads the upper neck's hinges carry: all without muscles, none with (the muscles
        hold the head; between in the start's continuation)."""
        self.vertebra_turns = np.array([j.alpha + j.gamma_0 for j in head_neck.chain.levels])
        """Each vertebra's MuJoCo body frame: its C7 frame turned back by its level's alpha + gamma_0."""

    def hinge_moments(self, psi: np.ndarray, rate: np.ndarray) -> list[float]:
        """Each hinge's whole moment on the body above it [N·m], bottom-up (:class:`.head.Head`)."""
        head, share = self.head_neck.head, self.preload_share
        if self.k == 1:
            return [head.moment(float(psi[0]), float(rate[0]), share)]
        return [head.atlas_moment(float(psi[0]), float(rate[0]), share),
                head.moment(float(psi[1]), float(rate[1]), share)]

    def field(self, base: Base, x: np.ndarray, v: np.ndarray) -> np.ndarray:
        """``f(x, ẋ)`` per unit mass (module docstring) at points ``x`` (…, 2) moving at ``v``."""
        R = frame_matrix(base.angle, 0.0, "exact")
        return (R.T @ (self.gravity - base.accel) - 2.0 * base.rate * v @ _S.T - base.angular * x @ _S.T
                + base.rate ** 2 * x)

    @property
    def open(self) -> np.ndarray:
        """Every level's facet mode (True: open), the chain's."""
        return self.chain.open

    @open.setter
    def open(self, value) -> None:
        self.chain.open = value

    def instant(self, y: np.ndarray, base: Base) -> Instant:
        """Solve the 3n + 3k equations at ``y = (q, ψ, q̇, ψ̇)`` under T1's motion ``base``, the facets in their
        modes (k bodies above the top vertebra, ψ one rotation per hinge, bottom-up)."""
        return self._solve(y, base)

    def equations(self, y: np.ndarray, base: Base) -> tuple[np.ndarray, np.ndarray]:
        """The rows ``a @ (q̈, ψ̈, F8, H) = b`` at ``y`` under ``base`` (every gap column where unilateral)."""
        return self._solve(y, base, matrix_only=True)

    def _solve(self, y: np.ndarray, base: Base, matrix_only: bool = False):
        n, c, k = self.n, self.chain.coords, self.k
        q, psi = y[:c * n], y[c * n:c * n + k]
        qd, psid = y[c * n + k:2 * c * n + k], y[2 * c * n + k:2 * c * n + 2 * k]
        chain_y = np.concatenate([q, qd])
        cp, shifted, rates = moving = self.chain.moving(chain_y)
        mass, inertia = self.chain.mass, self.chain.inertia
        vG = np.einsum("kcj,j->kc", cp.J_G, qd)
        lp = cp.origin + np.einsum("kab,kb->ka", np.array([frame_matrix(t, 0.0, "exact") for t in cp.theta]),
                                   self.load_points)
        force = mass[:, None] * self.field(base, cp.G, vG)
        loads = np.column_stack([force, _cross(cp.G - lp, force) - inertia * base.angular])
        theta, omega = float(cp.theta[-1]), float(cp.J_theta[-1] @ qd)
        bias_O = (shifted.J_O[-1].imag / COMPLEX_STEP) @ qd
        bias_theta = float((shifted.J_theta[-1].imag / COMPLEX_STEP) @ qd)
        moments = [m / self.moment_unit for m in self.hinge_moments(psi, psid)]
        loads[-1, 2] -= moments[0]
        above_force, above_moment = self._muscle_loads(y, cp, qd, psi, psid, lp, loads)
        a_chain, b_chain = self.chain.equations(chain_y, loads, moving)
        size = 3 * n + 3 * k
        cols_q, cols_psi = slice(0, c * n), slice(c * n, c * n + k)
        cols_f8 = slice(c * n + k, c * n + k + n)

        def cols_h(j: int) -> slice:
            return slice(c * n + k + n + 2 * j, c * n + k + n + 2 * j + 2)

        a = np.zeros((size, size + (c - 2) * n))
        b = np.zeros(size)
        a[:3 * n, cols_q] = a_chain[:, :c * n]
        a[:3 * n, cols_f8] = a_chain[:, c * n:]
        b[:3 * n] = b_chain
        # the first hinge: the top vertebra's load point; a point's acceleration = A_q q̈ + A_psi ψ̈ + bias
        r1 = frame_matrix(theta, 0.0, "exact") @ self.hinge_point
        hinge = cp.origin[-1] + r1
        A_q = cp.J_O[-1] + np.outer(_S @ r1, cp.J_theta[-1])
        A_psi = np.zeros((2, k))
        bias = bias_O + _S @ r1 * bias_theta - r1 * omega ** 2
        vel = A_q @ qd
        top = 3 * (n - 1)
        a[top:top + 2, cols_h(0)] = np.eye(2)  # −H on the top vertebra at the hinge
        arm = hinge - cp.G[-1]
        a[top + 2, cols_h(0)] = (-arm[1], arm[0])
        angle, rate = theta, omega
        for j in range(k):
            angle, rate = angle + float(psi[j]), rate + float(psid[j])
            turn = frame_matrix(angle, 0.0, "exact")
            rc = turn @ self.coms[j]
            G_q, G_psi = A_q + np.outer(_S @ rc, cp.J_theta[-1]), A_psi.copy()
            G_psi[:, :j + 1] += (_S @ rc)[:, None]
            G_bias = bias + _S @ rc * bias_theta - rc * rate ** 2
            G_v = vel + _S @ rc * rate
            m_j, I_j, row = self.masses[j], self.inertias[j], 3 * n + 3 * j
            a[row:row + 2, cols_q] = m_j * G_q
            a[row:row + 2, cols_psi] = m_j * G_psi
            a[row:row + 2, cols_h(j)] = -np.eye(2)
            b[row:row + 2] = m_j * self.field(base, hinge + rc, G_v) - m_j * G_bias
            a[row + 2, cols_q] = I_j * cp.J_theta[-1]
            a[row + 2, c * n:c * n + j + 1] = I_j  # the body's angle: θ_top + ψ_0 + … + ψ_j
            a[row + 2, cols_h(j)] = (-rc[1], rc[0])  # −(P_j − G_j) × H_j with P_j − G_j = −rc
            b[row + 2] = moments[j] - I_j * base.angular - I_j * bias_theta
            b[row:row + 2] += above_force[j]
            b[row + 2] += above_moment[j]
            if j + 1 < k:  # the hinge of the body above: its force −H_{j+1} and moment −M_{j+1} on this body
                rd = turn @ self.next_hinges[j]
                a[row:row + 2, cols_h(j + 1)] = np.eye(2)
                lever = rd - rc
                a[row + 2, cols_h(j + 1)] = (-lever[1], lever[0])
                b[row + 2] -= moments[j + 1]
                A_q = A_q + np.outer(_S @ rd, cp.J_theta[-1])
                A_psi = A_psi.copy()
                A_psi[:, :j + 1] += (_S @ rd)[:, None]
                bias = bias + _S @ rd * bias_theta - rd * rate ** 2
                vel = vel + _S @ rd * rate
                hinge = hinge + rd
        if matrix_only:
            return a, b
        sol = solve_modes(a, b, self.h_cols, self.f8_cols, self.chain.open)
        qdd, psidd = sol[cols_q], sol[cols_psi]
        theta_dd = float(cp.J_theta[-1] @ qdd) + bias_theta
        head_a = G_q @ qdd + G_psi @ psidd + G_bias
        hinge_a = A_q @ qdd + A_psi @ psidd + bias
        loads[-1, :2] -= sol[cols_h(0)]  # at the first hinge, the top vertebra's load point
        # the neck's whole load on the head: its hinge's and the muscles' on it (about the hinge)
        head_force = sol[cols_h(k - 1)] + above_force[-1]
        head_moment = moments[-1] + above_moment[-1] + _cross(rc, above_force[-1])
        return Instant(qdd, psidd, sol[cols_f8], head_force, head_moment, loads, cp, rates, hinge + rc, G_v,
                       head_a, hinge, vel, hinge_a, theta_dd)

    def body_frames(self, cp, qd: np.ndarray, psi: np.ndarray, psid: np.ndarray
                    ) -> dict[str, tuple[np.ndarray, float, np.ndarray, float]]:
        """Every body's MuJoCo frame (origin, angle, origin velocity, rate; chain units, T1's axes; :mod:`.muscles`)
        and, for the bodies above the top vertebra, their mass centres."""
        names = self.head_neck.chain.vertebrae
        frames = {names[0]: (np.zeros(2), 0.0, np.zeros(2), 0.0)}
        for i, name in enumerate(names[1:]):
            frames[name] = (cp.origin[i], float(cp.theta[i]) - self.vertebra_turns[i], cp.J_O[i] @ qd,
                            float(cp.J_theta[i] @ qd))
        theta, omega = float(cp.theta[-1]), float(cp.J_theta[-1] @ qd)
        r1 = frame_matrix(theta, 0.0, "exact") @ self.hinge_point
        hinge, vel = cp.origin[-1] + r1, cp.J_O[-1] @ qd + _S @ r1 * omega
        angle, rate = theta, omega
        above = ("C1", "head") if self.k == 2 else ("head",)
        for j, name in enumerate(above):
            angle, rate = angle + float(psi[j]), rate + float(psid[j])
            frames[name] = (hinge, angle - self.rest_turn, vel, rate)
            if j + 1 < self.k:
                rd = frame_matrix(angle, 0.0, "exact") @ self.next_hinges[j]
                hinge, vel = hinge + rd, vel + _S @ rd * rate
        return frames

    def muscle_state(self, y: np.ndarray):
        """The muscles' lengths, velocities [m, m/s] and pulls (:meth:`.muscles.MuscleSet.geometry`) at ``y``."""
        n, c, k = self.n, self.chain.coords, self.k
        q, qd = y[:c * n], y[c * n + k:2 * c * n + k]
        cp = self.chain.chain_pose(q.reshape(n, c))
        frames = self.body_frames(cp, qd, y[c * n:c * n + k], y[2 * c * n + k:2 * c * n + 2 * k])
        return self.muscles.geometry(frames, self.head_neck.length)

    @cached_property
    def _muscle_targets(self) -> tuple[np.ndarray, np.ndarray, list[tuple[str, int, np.ndarray]]]:
        """Where the muscles' path points act (:attr:`.muscles.MuscleSet.points`' order): the moving vertebra's index
        of each point on one, the mask of those points, and per body above the top vertebra its name, index and
        mask."""
        pts = self.muscles.points
        names = self.head_neck.chain.vertebrae
        index = {name: i for i, name in enumerate(names[1:])}
        body = [pts.bodies[b] for b in pts.body]
        on = np.array([index.get(b, -1) for b in body])
        above = [(name, j, np.array([b == name for b in body]))
                 for j, name in enumerate(("C1", "head") if self.k == 2 else ("head",))]
        return on[on >= 0], on >= 0, above

    def _muscle_loads(self, y, cp, qd, psi, psid, lp, loads) -> tuple[np.ndarray, np.ndarray]:
        """Add the muscles' forces on the vertebrae to ``loads`` (at their load points ``lp``); return their
        forces and moments (about the mass centres) on the bodies above the top vertebra (chain units)."""
        force_above, moment_above = np.zeros((self.k, 2)), np.zeros(self.k)
        if self.muscles is None:
            return force_above, moment_above
        frames = self.body_frames(cp, qd, psi, psid)
        lengths, speeds, pulls = self.muscles.geometry(frames, self.head_neck.length)
        tensions = -self.muscles.bank.forces(lengths, speeds, y[2 * self.n_accel:]) / self.head_neck.force
        forces = tensions[pulls.muscle, None] * pulls.pull
        vertebra, on_vertebra, above = self._muscle_targets
        r, f = pulls.x[on_vertebra] - lp[vertebra], forces[on_vertebra]
        for column, values in ((0, f[:, 0]), (1, f[:, 1]), (2, _cross(r, f))):
            np.add.at(loads[:, column], vertebra, values)
        for body, j, here in above:
            o, angle = frames[body][0], frames[body][1] + self.rest_turn
            r = pulls.x[here] - (o + frame_matrix(angle, 0.0, "exact") @ self.coms[j])
            force_above[j] += forces[here].sum(axis=0)
            moment_above[j] += float(np.sum(_cross(r, forces[here])))
        return force_above, moment_above

    def rhs(self, y: np.ndarray, base: Base) -> np.ndarray:
        """``ẏ`` at ``y`` under ``base`` (the activations' rates last, from :attr:`ctrl`)."""
        inst = self.instant(y, base)
        out = [y[self.n_accel:2 * self.n_accel], inst.qdd, inst.psidd]
        if self.muscles is not None:
            act = y[2 * self.n_accel:]
            out.append(self.muscles.bank.activation_rates(self.ctrl, act))
        return np.concatenate(out)

    def embed(self, z: np.ndarray) -> np.ndarray:
        """The state ``y`` at rest with the contact coordinates and ψ ``z = (x23, x32 per level, ψ)``, every gap 0,
        every muscle at :attr:`rest_activation`."""
        n, c = self.n, self.chain.coords
        q = np.zeros((n, c))
        q[:, :2] = z[:2 * n].reshape(n, 2)
        return np.concatenate([q.ravel(), z[2 * n:], np.zeros(self.n_accel), self.rest_activation])

    def static_start(self) -> tuple[np.ndarray, float, int]:
        """The state at rest in the static equilibrium with T1 held (module docstring): ``(y, max |acceleration|,
        iterations)``.

        Raises
        ------
        ConvergenceError
            At row 0, when Newton's method does not converge.
        """
        z = np.concatenate([self.model.q0[:, 3:5].ravel(), np.zeros(self.k)])
        if self.muscles is None:
            return self._rest(z)
        iterations = 0
        for activation, share in self.muscles.start_path():  # by continuation, as the engine's start
            self.rest_activation, self.ctrl, self.preload_share = activation, activation.copy(), share
            y, residual, steps = self._rest(z)
            z, iterations = np.concatenate([y[:self.n_accel].reshape(-1)[self._kept()]]), iterations + steps
        return y, residual, iterations

    def _rest_accelerations(self, z: np.ndarray) -> np.ndarray:
        """The accelerations of the contact coordinates and ψ at rest at ``z`` with T1 held."""
        return self.rhs(self.embed(z), HELD)[self.n_accel:2 * self.n_accel][self._kept()]

    def _kept(self) -> np.ndarray:
        """The contact coordinates and the hinges' rotations among the positions (no gaps)."""
        n, c, k = self.n, self.chain.coords, self.k
        return np.concatenate([np.arange(c * n).reshape(n, c)[:, :2].ravel(), c * n + np.arange(k)])

    def _rest(self, z: np.ndarray) -> tuple[np.ndarray, float, int]:
        """The rest state from ``z``: :meth:`_newton`, else :meth:`_continued`; its error where neither converges."""
        try:
            return self._newton(z)
        except ConvergenceError as failure:
            found = self._continued(z)
            if found is None:
                raise failure from None
            return found

    def _continued(self, home: np.ndarray) -> tuple[np.ndarray, float, int] | None:
        """The rest state by continuation from ``home``: the residual ``a(z) − (1 − s) a(home)`` (zero at home for
        s = 0, the equations of rest at s = 1) solved by :meth:`_newton` from s = 0 to 1, each solution the next
        one's start, in increments of :data:`STATIC_CONTINUATION_STEP` halved where a solve fails (at most
        :data:`STATIC_CONTINUATION_HALVINGS` times); None if it does not reach s = 1."""
        r0 = self._rest_accelerations(home)
        z, s, ds, total = home, 0.0, STATIC_CONTINUATION_STEP, 0
        while s < 1.0:
            t = min(1.0, s + ds)
            try:
                y, residual, steps = self._newton(z, (1.0 - t) * r0)
            except ConvergenceError:
                ds *= 0.5
                if ds < STATIC_CONTINUATION_STEP * 0.5 ** STATIC_CONTINUATION_HALVINGS:
                    return None
                continue
            z, s, total = y[:self.n_accel][self._kept()], t, total + steps
        return y, residual, total

    def _newton(self, z: np.ndarray, offset: np.ndarray | float = 0.0) -> tuple[np.ndarray, float, int]:
        """Newton's method of :meth:`static_start` from ``z`` (contact coordinates, ψ) on the rest accelerations less
        ``offset``: each step capped at :data:`STATIC_MAX_STEP`, then halved until the residual falls (at most
        :data:`STATIC_HALVINGS` times); it gives up after :data:`STATIC_ITERATIONS`, or after :data:`STATIC_STALL`
        iterations without a new lowest residual."""
        n, k = self.n, self.k
        scale = np.concatenate([np.full(2 * n, self.size), np.ones(k)])

        def accelerations(x: np.ndarray) -> np.ndarray:
            return self._rest_accelerations(x) - offset

        r = accelerations(z)
        h = 1e-7 * scale
        norm = float(np.linalg.norm(r))
        best, since = norm, 0
        for iteration in range(1, STATIC_ITERATIONS + 1):
            jac = np.empty((z.size, z.size))
            for i in range(z.size):
                e = np.zeros(z.size)
                e[i] = h[i]
                jac[:, i] = (accelerations(z + e) - accelerations(z - e)) / (2 * h[i])
            step = np.linalg.solve(jac, r)
            step *= min(1.0, STATIC_MAX_STEP / float(np.max(np.abs(step) / scale)))  # no leap off the facets' arcs
            for _ in range(STATIC_HALVINGS):  # backtracking: halve the step until the residual falls
                trial = accelerations(z - step)
                if float(np.linalg.norm(trial)) < norm:
                    break
                step = 0.5 * step
            else:
                trial = accelerations(z - step)
            z, r = z - step, trial
            if np.max(np.abs(step) / scale) < STATIC_STEP_TOL:
                return self.embed(z), float(np.max(np.abs(r))), iteration
            norm = float(np.linalg.norm(r))
            best, since = (norm, 0) if norm < best else (best, since + 1)
            if since >= STATIC_STALL:
                break
        raise ConvergenceError(0, 0.0, f"no static equilibrium under gravity with T1 held: Newton's step still "
                                       f"{np.max(np.abs(step) / scale):.3g} (relative) after {iteration} iterations"
                                       + (f", the last {STATIC_STALL} without a lower residual" if since >= STATIC_STALL
                                          else ""))


@dataclass
class HeadNeckHistory:
    """The reference's head–neck history: the engine's impact columns (SI, MuJoCo axes) at the pulse's rows, the
    chain's own result table (docs/CHAIN.md §5, the description's units), the start and the integrator's record."""

    columns: dict[str, np.ndarray]
    chain_columns: dict[str, np.ndarray]
    method: str
    rtol: float
    start_residual: float
    start_iterations: int
    integrator: list[IntegratorRecord] = field(default_factory=list)
    failure: ConvergenceError | None = None
    wall_s: float = 0.0
    warnings: list[str] = field(default_factory=list)
    """Where the run leaves the range of the model: the levels' laws
    (:meth:`.chain_history.ChainHistory.range_warnings`) and the C0–C2 hinge's tested moment."""
    facets: str = "bilateral"
    events: list[FacetEvent] = field(default_factory=list)
    """Every facet opening and closing (unilateral runs; :mod:`.facet_events`), SI-free: the chain's units."""

    def write_csv(self, path, source: str = "") -> None:
        """Write the impact columns, completely or not at all."""
        comments = [f"mjjoint dynamic reference, head-neck chain {source} with T1 driven by a pulse "
                    f"({self.method}, rtol {self.rtol:g}); SI, MuJoCo axes (X anterior, Z superior, +Y flexion)",
                    f"start at rest in the static equilibrium under gravity with T1 held (max |acceleration| "
                    f"{self.start_residual:.3g} after {self.start_iterations} Newton iterations)"]
        if self.failure is not None:
            comments.append(str(self.failure))
        if self.facets == "unilateral":
            comments.append("unilateral facets (open where F8 would pull, inelastic closing): " + (", ".join(
                f"L{e.level + 1} {e.kind} at {e.t * 1e3:.6g} ms" for e in self.events) or "none opened"))
        write_csv_atomic(path, self.columns, comments)


def _hinge_values(neck, psi: np.ndarray) -> dict[str, float]:
    """The upper neck's columns at its hinges' rotations ``psi`` (bottom-up): ``c0c2_rot_deg`` (O–C2: their sum)
    and ``c0c2_moment`` (the curve moment of the hinge on C2: the lumped one, or C1–C2), and with two joints each
    joint's rotation and curve moment."""
    if neck.atlas is None:
        return {"c0c2_rot_deg": math.degrees(psi[0]), "c0c2_moment": neck.laws[0].curve(float(psi[0]))}
    c1c2, c0c1 = float(psi[0]), float(psi[1])
    m12 = neck.laws[1].curve(c1c2)
    return {"c0c2_rot_deg": math.degrees(c1c2 + c0c1), "c0c2_moment": m12, "c0c1_rot_deg": math.degrees(c0c1),
            "c1c2_rot_deg": math.degrees(c1c2), "c0c1_moment": neck.laws[0].curve(c0c1), "c1c2_moment": m12}


def _mj(v: np.ndarray) -> tuple[float, float]:
    """Paper (x2, y2) → MuJoCo (X, Z) = (−x2, y2)."""
    return -float(v[0]), float(v[1])


class _Recorder:
    """Collects one row of the engine's impact columns per pulse row (module docstring's outputs)."""

    def __init__(self, dynamics: HeadNeckDynamics, motion: BaseMotion):
        self.d, self.motion = dynamics, motion
        self.rows: dict[str, list[float]] = {}
        self.steps: list[ChainStep] = []
        self.open: list[np.ndarray] = []
        self.loads: list[np.ndarray] = []
        self.head0: float | None = None

    def base(self, t: float, start: bool = False) -> Base:
        """T1's motion at ``t``; at the start (row 0) at rest before the pulse acts: its rate, no acceleration."""
        if start:
            return Base(np.zeros(2), 0.0, self.motion.angle(t, 1), 0.0)
        length = self.d.head_neck.length
        return Base(self.motion.acceleration(t) / length, self.motion.angle(t), self.motion.angle(t, 1),
                    self.motion.angle(t, 2))

    def record(self, t: float, y: np.ndarray, wall: float, message: str, start: bool = False) -> None:
        d, n, c = self.d, self.d.n, self.d.chain.coords
        hn = d.head_neck
        length, force = hn.length, hn.force
        base = self.base(t, start)
        inst = d.instant(y, base)
        cp = inst.pose
        k = d.k
        psi, qd, psid = y[c * n:c * n + k], y[c * n + k:2 * c * n + k], y[2 * c * n + k:2 * c * n + 2 * k]
        R = frame_matrix(base.angle, 0.0, "exact")
        theta, omega = float(cp.theta[-1]), float(cp.J_theta[-1] @ qd)

        def world_accel(x, v, a):  # a point's acceleration in the resting T1's axes [m/s²]
            rel = a + 2 * base.rate * _S @ v + base.angular * _S @ x - base.rate ** 2 * x
            return (base.accel + R @ rel) * length

        head_angle = base.angle + theta + float(np.sum(psi))
        if self.head0 is None:
            self.head0 = head_angle
        head_a = world_accel(inst.head_G, inst.head_v, inst.head_a)
        hinge_a = world_accel(inst.hinge, inst.hinge_v, inst.hinge_a)
        t1_axis = R @ np.array([-1.0, 0.0])  # T1's anterior axis
        axes = theta + float(np.sum(psi)) - d.rest_turn
        anterior = frame_matrix(axes, 0.0, "exact") @ np.array([-1.0, 0.0])
        superior = frame_matrix(axes, 0.0, "exact") @ np.array([0.0, 1.0])
        offset = R @ inst.head_G * length
        position = self.motion.position(t)
        values = {
            "t": t, "T1_x": _mj(position)[0], "T1_z": _mj(position)[1], "T1_rot_deg": math.degrees(base.angle),
            "head_rot_deg": math.degrees(head_angle - self.head0),
            "head_omega": base.rate + omega + float(np.sum(psid)),
            "head_alpha": base.angular + inst.theta_dd + float(np.sum(inst.psidd)),
            "head_ax": _mj(head_a)[0], "head_az": _mj(head_a)[1],
            "head_x_rel_T1": _mj(offset)[0], "head_z_rel_T1": _mj(offset)[1],
            **_hinge_values(hn.head.upper_neck, psi),
            "Fx": float(inst.H @ anterior) * force, "Fz": -float(inst.H @ superior) * force,
            "My": -inst.moment * d.moment_unit,
            "T1_ax_local": float(base.accel @ t1_axis) * length, "OC_ax_local": float(R.T @ hinge_a @ [-1.0, 0.0]),
        }
        for key, value in values.items():
            self.rows.setdefault(key, []).append(float(value))
        q = y[:c * n].reshape(n, c)
        absolute = d.chain.absolute(cp, q, inst.F8)
        self.open.append(d.open.copy())
        step = StepInput(inst.loads, 0.0, np.zeros_like(inst.rates), inst.rates)
        parts = d.chain.system.residual(absolute, step)[1]
        self.steps.append(ChainStep(absolute, parts, SolveRecord(True, message, 0), wall))
        self.loads.append(inst.loads)

    def columns(self) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray], list[str]]:
        """The impact columns, the chain's table and the range warnings (the levels' laws, the hinge's tests).

        Every recorded row is one chain step (:meth:`record` appends both), so the chain's table has the rows of the
        impact columns."""
        d = self.d
        hn = d.head_neck
        out = {k: np.array(v) for k, v in self.rows.items()}
        history = ChainHistory(d.model, ChainLoads(out["t"], np.array(self.loads)), self.steps)
        chain = chain_columns(history)
        notes = history.range_warnings()
        neck = hn.head.upper_neck
        for joint, law in zip(neck.joints, neck.laws, strict=True):
            moment, tested = np.abs(out[f"{joint.lower()}_moment"]), law.tested_moment
            if moment.max() > tested:
                i = int(np.argmax(moment))
                notes.append(f"{joint[:2]}-{joint[2:]} moment {moment[i]:.3g} N m at t = {out['t'][i]:.4g} s exceeds "
                             f"the {tested:g} N m of its tests: its curve is extrapolated there")
        for k, joint in enumerate(hn.chain.levels, start=1):
            out[f"L{k}.rot_deg"] = np.degrees(chain[f"L{k}.gamma"] - joint.gamma_0)
            out[f"L{k}.F8"] = chain[f"L{k}.F8"] * hn.force
            for e, name in zip(joint.elements, hn.element_names[k - 1], strict=True):
                out[f"L{k}.{name}"] = chain[f"L{k}.f{e.id}_mag"] * hn.force
            if len(d.h_cols):
                out[f"L{k}.facet_open"] = np.array([float(o[k - 1]) for o in self.open])
        return out, chain, notes


def solve_head_neck(head_neck: HeadNeck, pulse: Pulse, *, duration: float | None = None, method: str = "Radau",
                    rtol: float = DEFAULT_RTOL, progress=None, facets: str = "bilateral") -> HeadNeckHistory:
    """The head–neck chain under ``pulse`` from rest in its static equilibrium (module docstring).

    Parameters
    ----------
    head_neck : HeadNeck
    pulse : Pulse
        Its rows are the output rows; the accelerations are linear, the angle a cubic spline between them.
    duration : float, optional
        Stop at the last row at or before this time [s] (a relative 1e-12 over it counts as at it; default: the
        pulse's end; before the second row: the static start only, as the engine's run). T1's angle is still the spline
        through every row of the pulse (a spline through fewer rows would differ near its end).
    method, rtol
        scipy's stiff integrator and its relative tolerance (:func:`.dynamic.check_integrator`).
    progress : callable, optional
        Called with the number of rows done.
    facets : {"bilateral", "unilateral"}
        Unilateral: every level's facets open where F8 would pull and close, inelastically, where they meet
        (:mod:`.facet_events`; every level closed at the start); columns ``L{k}.facet_open`` and the history's
        ``events``.

    Returns
    -------
    HeadNeckHistory
        The rows reached; ``failure`` says at which row and time the integrator stopped and why.

    Raises
    ------
    InputError
        Bad method or tolerance, a vertebra without mass properties.
    ConvergenceError
        No static start.
    """
    check_integrator(method, rtol)
    check_facets(facets)
    begin = time.perf_counter()
    model = ChainModel(head_neck.chain, head_neck.loads0())
    dynamics = HeadNeckDynamics(head_neck, model, facets == "unilateral")
    n, c = dynamics.n, dynamics.chain.coords
    y, residual, iterations = dynamics.static_start()
    motion = BaseMotion(pulse)
    # at rest relative to T1, which turns at the spline's initial rate (Base.rate): the whole neck turns with it
    recorder = _Recorder(dynamics, motion)
    recorder.record(0.0, y, time.perf_counter() - begin, "static start", start=True)
    line = None if dynamics.muscles is None else DelayLine(dynamics.muscles)
    if line is not None:
        dynamics.ctrl = line.record(0.0, dynamics.muscles.scaled_lengths(dynamics.muscle_state(y)[0]))
    records = [IntegratorRecord(message="start")]
    if progress is not None:
        progress(1)
    interval = float(np.min(np.diff(pulse.t)))
    motion_scale = MOTION_SCALE * dynamics.size
    positions = np.concatenate([np.full(c * n, motion_scale), np.full(dynamics.k, MOTION_SCALE)])
    atol = rtol * np.concatenate([positions, positions / interval, np.full(dynamics.n_act, MOTION_SCALE)])
    start_gamma = np.array([p.gamma for p in dynamics.chain.chain_pose(y[:c * n].reshape(n, c)).levels])
    rows = motion.a / head_neck.length

    def base(t: float, accel: np.ndarray) -> Base:
        return Base(accel, motion.angle(t), motion.angle(t, 1), motion.angle(t, 2))

    def rhs(t: float, yy: np.ndarray, accel: np.ndarray) -> np.ndarray:
        return dynamics.rhs(yy, base(t, accel))

    modes = (FacetModes(dynamics, lambda t, yy, accel: dynamics.equations(yy, base(t, accel)))
             if facets == "unilateral" else None)

    def rotation(yy: np.ndarray) -> float:
        levels = dynamics.chain.chain_pose(yy[:c * n].reshape(n, c)).levels
        return float(np.max(np.abs(np.array([p.gamma for p in levels]) - start_gamma)))

    def on_row(k: int, y_row: np.ndarray, record: IntegratorRecord, wall: float) -> None:
        recorder.record(float(pulse.t[k]), y_row, wall, record.message)
        records.append(record)
        if line is not None:  # the controls of the next interval (module muscles)
            dynamics.ctrl = line.record(float(pulse.t[k]), dynamics.muscles.scaled_lengths(
                dynamics.muscle_state(y_row)[0]))

    last = rows_until(pulse.t, duration)
    failure = integrate_rows(rhs, y, pulse.t[:last], rows[:last], rotation=rotation, what="a level's rotation",
                             cause=divergence_cause(head_neck.chain.physics), method=method, rtol=rtol, atol=atol,
                             on_row=on_row, progress=progress, modes=modes)
    columns, chain, notes = recorder.columns()
    return HeadNeckHistory(columns, chain, method, rtol, residual, iterations, records, failure,
                           time.perf_counter() - begin, notes, facets, modes.events if modes is not None else [])
