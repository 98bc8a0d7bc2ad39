"""A chain prepared for solving: one :class:`~.model.SolverModel` per level, concatenated arrays.

Initialisation (docs/CHAIN.md §4): the x-ray configuration composes the levels' initial
contacts bottom-up; the section 5.1 forces are found top-down. The top level is
exactly a single joint under the top vertebra's loads. Every level below carries, on its
superior vertebra, that vertebra's own loads plus the reaction of the level above. That
wrench is resolved at the vertebra's load point in the level's inferior frame, which is
what :class:`~.model.SolverModel` takes as its load row 0. Each level's reference vectors
I_j (MODEL.md §8) then make the chain's t = 0 state its section 5.1 state.
"""

from __future__ import annotations

import numpy as np

from ..joint.joint import frame_matrix
from ..joint.model import Channels, SolverModel
from ..law.law import LawSet
from .chain_description import Chain

#: Columns of one vertebra's unknowns in the chain's unknown vector (docs/CHAIN.md §3).
OX, OY, THETA, X23, X32, F8 = range(6)
BLOCK = 6


def _cross(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


class ChainModel:
    """A chain with the reference vectors of every level, ready for :class:`~.chain.ChainSystem`.

    Parameters
    ----------
    chain : Chain
    first_loads : ndarray, shape (n, 3)
        ``(F13, F23, M3)`` on every moving vertebra at load row 0 (inertial components).

    Attributes
    ----------
    models : list of SolverModel
        Level ``k`` prepared as a joint in its level frame.
    rho, eta : ndarray, shapes (n, 2), (n,)
        Placement of every level frame in its inferior vertebra's frame.
    level_of : ndarray of int, shape (E,)
        The level of each of the chain's E elements (levels' elements concatenated).
    P1, P2, I, u : ndarray, shape (E, 2)
        Inferior points (level frame), superior points (superior frame), reference
        vectors and component signs (level frame).
    law : LawSet
        All law channels, :attr:`channels`' order: component model, the x components of all E elements, then the y
        components; axial model, one per element; elements of both models, the x, then the y components of the
        component-model ones, then the axial ones.
    channels : Channels
        The law channels of the chain's E elements, each in its own element model.
    q0 : ndarray, shape (n, 6)
        The t = 0 state: per moving vertebra its frame origin (inertial), absolute angle,
        and the contact coordinates and facet force of the level below it.
    """

    def __init__(self, chain: Chain, first_loads):
        self.chain = chain
        n = self.n = chain.n_levels
        joints = chain.levels
        first_loads = np.asarray(first_loads, dtype=float).reshape(n, 3)
        self.rho = np.array([f[0] for f in chain.frames])  # level-frame origin, inferior vertebra frame
        self.eta = np.array([f[1] for f in chain.frames])  # level-frame angle
        relative = np.array([j.alpha + j.gamma_0 for j in joints])  # superior frame in the level frame
        theta0 = np.cumsum(self.eta + relative)  # absolute angle of every moving vertebra at t = 0
        models: list[SolverModel] = [None] * n
        reaction = np.zeros(3)  # wrench of the level above on vertebra k + 1, at its load point, its frame
        for k in range(n - 1, -1, -1):
            force = frame_matrix(theta0[k], 0.0, "exact").T @ first_loads[k, :2] + reaction[:2]
            models[k] = SolverModel(joints[k], (*(frame_matrix(relative[k], 0.0, "exact") @ force),
                                                first_loads[k, 2] + reaction[2]))
            if k:
                place = frame_matrix(self.eta[k], 0.0, "exact")
                local = place.T @ (np.array(joints[k - 1].c7_load_point) - self.rho[k])
                wrench = self._reaction(models[k], local)
                reaction = np.array([*(place @ wrench[:2]), wrench[2]])
        self.models = models
        counts = [m.n for m in models]
        self.channels = Channels([mdl for m in models for mdl in m.joint.element_models])
        self.level_of = np.repeat(np.arange(n), counts)
        self.offsets = np.concatenate([[0], np.cumsum(counts)])
        self.E = int(self.offsets[-1])
        for name in ("P1", "P2", "I", "u"):
            setattr(self, name, np.vstack([getattr(m, name) for m in models]))
        self.kappa = np.concatenate([m.kappa for m in models])
        self.L0 = np.concatenate([m.L0 for m in models])
        self.alpha = np.array([j.alpha for j in joints])
        self.A = np.array([m.A for m in models])
        self.p12 = np.array([m.p12 for m in models])
        self.p22 = np.array([m.p22 for m in models])
        self.t1_facets = [j.t1_facet for j in joints]
        self.c7_facets = [j.c7_facet for j in joints]
        self.law = self._law_set()
        self.q0 = self._initial_state(theta0)

    @staticmethod
    def _reaction(model: SolverModel, load_point) -> np.ndarray:
        """Wrench of a level's t = 0 forces on its inferior vertebra at ``load_point``, level frame."""
        lay = model.layout
        z = model.z0
        f = np.column_stack([z[lay.fx], z[lay.fy]])  # elements, then the facet force; on the superior
        geo = model.geometry(z[lay.X23], z[lay.X32], z[lay.GAMMA])
        points = np.vstack([model.P1, geo.C]) - load_point
        return -np.array([*f.sum(axis=0), _cross(points, f).sum()])

    def _law_set(self) -> LawSet:
        """Every level's law channels in the chain's order (:class:`~.model.Channels` of all the chain's elements:
        the x components of its component-model elements, then their y components, then its axial elements), laws
        through failure (MODEL.md §18; axial elements only, :class:`~.model.SolverModel` refuses them in the
        component model) with their ``L0`` for the strain rate."""
        ch = self.channels
        a, names, failure = np.empty((ch.size, 5)), [""] * ch.size, [None] * ch.size
        for k, (m, level) in enumerate(zip(self.models, self.chain.level_names, strict=True)):
            for local, c in enumerate(self.level_channels(k)):
                a[c], names[c], failure[c] = m.law.a[local], f"{level}.{m.law.names[local]}", m.law.failure[local]
        physics = self.chain.physics
        lengths = np.where(ch.part == 2, self.L0[ch.element], 1.0) if len(ch.axial) else None
        return LawSet(a, physics.law_form, physics.slack, names, failure, lengths)

    def level_channels(self, k: int) -> np.ndarray:
        """Indices of level ``k``'s law channels, in its own :class:`SolverModel`'s order."""
        own = self.models[k].channels
        return self.channels.index(self.offsets[k] + own.element, own.part)

    def _initial_state(self, theta0) -> np.ndarray:
        q = np.empty((self.n, 6))
        origin, angle = np.zeros(2), 0.0
        for k, m in enumerate(self.models):
            lay = m.layout
            z = m.z0
            geo = m.geometry(z[lay.X23], z[lay.X32], z[lay.GAMMA])
            local = self.rho[k] + frame_matrix(self.eta[k], 0.0, "exact") @ geo.O3
            origin = origin + frame_matrix(angle, 0.0, "exact") @ local
            angle = theta0[k]
            q[k] = (*origin, angle, z[lay.X23], z[lay.X32], z[lay.F8])
        return q
