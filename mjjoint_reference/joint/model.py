"""The joint prepared for solving: arrays, the unknown-vector layout, the §5.1 initial state.

A :class:`SolverModel` is built once per joint and first load row and is then reused by
every solver and every load step (and by chains and sweeps) without re-reading files.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..law.law import LawSet
from .joint import Joint, frame_matrix


@dataclass(frozen=True)
class Layout:
    """Indices of Table 2.1's unknowns in the vector ``z`` (MODEL.md §7), for ``n`` elements.

    ``z = (x23, y23, x32, y32, F12, F22, M2, gamma, F8, d_x[n], d_y[n], f_x[n+1], f_y[n+1])``;
    the last entry of ``f_x`` and ``f_y`` is the facet force f8. ``size = 11 + 4n``.
    """

    n: int
    X23 = 0
    Y23 = 1
    X32 = 2
    Y32 = 3
    F12 = 4
    F22 = 5
    M2 = 6
    GAMMA = 7
    F8 = 8

    @property
    def size(self) -> int:
        return 11 + 4 * self.n

    @property
    def dx(self) -> slice:
        return slice(9, 9 + self.n)

    @property
    def dy(self) -> slice:
        return slice(9 + self.n, 9 + 2 * self.n)

    @property
    def fx(self) -> slice:
        """f_jx of the elements and, last, f8x."""
        return slice(9 + 2 * self.n, 10 + 3 * self.n)

    @property
    def fy(self) -> slice:
        return slice(10 + 3 * self.n, 11 + 4 * self.n)


class Channels:
    """The law channels of elements each in its own element model (MODEL.md §5a, §5b, §11 ``element_model``).

    Channel order: the x components of the component-model elements, then their y components, then one channel per
    axial element, each group in element order (a joint of one model: the x of all elements, then the y; or one per
    element).

    Parameters
    ----------
    models : sequence of {"component", "axial"}
        Every element's model.

    Attributes
    ----------
    comp, axial : ndarray of int
        The component-model and the axial elements.
    element : ndarray of int
        The element of every channel.
    part : ndarray of int
        What every channel is of its element: 0 its x component, 1 its y component, 2 its axial deflection.
    size : int
        The number of channels.
    a : slice
        The axial elements' channels.
    """

    def __init__(self, models: Sequence[str]) -> None:
        component = np.array([mdl == "component" for mdl in models], dtype=bool)
        self.comp = np.flatnonzero(component)
        self.axial = np.flatnonzero(~component)
        self.element = np.concatenate([self.comp, self.comp, self.axial])
        nc = len(self.comp)
        self.part = np.repeat([0, 1, 2], [nc, nc, len(self.axial)])
        self.size = len(self.element)
        self.a = slice(2 * nc, self.size)

    def index(self, element: np.ndarray, part: np.ndarray) -> np.ndarray:
        """The channels of ``(element, part)`` pairs (arrays of the same shape)."""
        lookup = {(int(e), int(p)): c for c, (e, p) in enumerate(zip(self.element, self.part, strict=True))}
        return np.array([lookup[int(e), int(p)] for e, p in zip(np.ravel(element), np.ravel(part), strict=True)],
                        dtype=int)

    @property
    def mixed(self) -> bool:
        """Whether the elements are of both models."""
        return len(self.comp) > 0 and len(self.axial) > 0



@dataclass(frozen=True)
class Geometry:
    """Positions at one configuration (MODEL.md §3–§4), inertial components.

    ``C``: contact point; ``O3``: C7 frame origin; ``r2``: C7 points (n, 2); ``R``: element
    vectors r(2,j) − p(1,j) (n, 2); ``r22``: load point; ``normal``: T1 facet normal n(x23).
    """

    c1: np.ndarray
    c2: np.ndarray
    C: np.ndarray
    O3: np.ndarray
    M: np.ndarray
    r2: np.ndarray
    R: np.ndarray
    r22: np.ndarray
    normal: np.ndarray
    gamma: float


class SolverModel:
    """A joint with its reference vectors I_j, ready for the solvers.

    Parameters
    ----------
    joint : Joint
        The validated joint.
    first_loads : (float, float, float)
        ``(F13, F23, M3)`` of load row 0: the section 5.1 state is in equilibrium with it.

    Attributes
    ----------
    P1, P2 : ndarray, shape (n, 2)
        T1 points in (x2, y2) and C7 points in (x32, y32).
    kappa : ndarray, shape (n,)
        +1 tension, −1 compression.
    u : ndarray, shape (n, 2)
        Component-model signs u_ji = kappa_j sigma_ji (MODEL.md §5a, erratum E4).
    I : ndarray, shape (n, 2)
        Reference vectors (MODEL.md §8).
    L0 : ndarray, shape (n,)
        Reference lengths |I_j|.
    channels : Channels
        The law channels of the elements, each in its own element model.
    law : LawSet
        Law channels (``channels``' order): 2n (x components, then y) in the component model, n in the axial model.
    z0 : ndarray, shape (11 + 4n,)
        The section 5.1 state (``reference = "section_5_1"``), or the Newton initial guess at
        the x-ray configuration (``"explicit"``).
    """

    def __init__(self, joint: Joint, first_loads):
        self.joint = joint
        self.n = len(joint.elements)
        self.layout = Layout(self.n)
        self.alpha = joint.alpha
        self.A = frame_matrix(joint.alpha, 0.0, "exact")
        self.p12 = np.array(joint.t1_facet_origin)
        self.p22 = np.array(joint.c7_load_point)
        self.P1 = np.array([e.t1_point for e in joint.elements])
        self.P2 = np.array([e.c7_point for e in joint.elements])
        self.kappa = np.array([e.kappa for e in joint.elements], dtype=float)
        self.names = [e.name for e in joint.elements]
        self.ids = [e.id for e in joint.elements]
        constants = np.array([e.constants for e in joint.elements])
        geo = self.geometry(joint.x23_0, joint.x32_0, joint.gamma_0)
        self.u = self._component_signs(geo.R)
        failure = [e.law for e in joint.elements]
        ch = self.channels = Channels(joint.element_models)
        if any(failure[k] is not None for k in ch.comp):
            raise InputError("element_model", "'axial' for an element with a law through failure (MODEL.md §18)",
                             joint.element_model)
        names = ([f"{self.names[k]}.x" for k in ch.comp] + [f"{self.names[k]}.y" for k in ch.comp]
                 + [self.names[k] for k in ch.axial])
        self.law = LawSet(constants[ch.element], joint.law_form, joint.slack, names,
                          [failure[k] for k in ch.element])
        self.tested_lo, self.tested_hi = self._tested_ranges()
        if joint.reference_mode == "section_5_1":
            forces, f8 = self._section_5_1_forces(geo, first_loads)
            self.I = self._reference_from_forces(geo, forces)
        else:
            self.I = self._explicit_reference(geo)
        self.L0 = np.hypot(self.I[:, 0], self.I[:, 1])
        if len(ch.axial):  # a failure law's strain rate is its deflection rate over L0 (MODEL.md §18)
            self.law.lengths = np.where(np.arange(ch.size) >= ch.a.start, self.L0[ch.element], 1.0)
        if joint.reference_mode == "explicit":
            forces = self.law_forces(geo.R - self.I, np.zeros(self.law.a.shape[0]))
            f8 = np.zeros(2)
        self.z0 = self.state_vector(geo, forces, f8)

    # -- geometry -------------------------------------------------------------------------------
    def geometry(self, x23, x32, gamma) -> Geometry:
        """Positions at contact coordinates (x23, x32) and rotation gamma (eqs 2.5, A.5)."""
        j = self.joint
        f1, s1, _ = j.t1_facet.derivatives(x23)
        f2, _, _ = j.c7_facet.derivatives(x32)
        c1 = np.array([x23, f1])
        c2 = np.array([x32, f2])
        M = frame_matrix(self.alpha, gamma, j.trig)
        C = self.p12 + self.A @ c1
        O3 = C - M @ c2
        r2 = O3 + self.P2 @ M.T
        normal = self.A @ np.array([-s1, 1.0]) / np.sqrt(1.0 + s1 * s1)
        return Geometry(c1, c2, C, O3, M, r2, r2 - self.P1, O3 + M @ self.p22, normal, gamma)

    def _component_signs(self, R) -> np.ndarray:
        sigma = np.sign(R)
        for k, e in enumerate(self.joint.elements):
            if e.component_signs is not None:
                sigma[k] = e.component_signs
            elif self.joint.element_models[k] == "component" and np.any(sigma[k] == 0.0):
                raise InputError(f"elements[{k}].component_signs",
                                 "explicit signs: a component of R_j is zero at the initial state", None)
        return self.kappa[:, None] * sigma

    def _tested_ranges(self):
        lo, hi = [], []
        for e in self.joint.elements:
            rng = e.tested_range or (-np.inf, np.inf)
            lo.append(rng[0])
            hi.append(rng[1])
        element = self.channels.element
        return np.array(lo)[element], np.array(hi)[element]

    # -- section 5.1 ----------------------------------------------------------------------------
    def _section_5_1_forces(self, geo: Geometry, loads):
        """Section 5.1: preloads along the element lines, two unknown static forces and F8.

        Returns the element forces on C7 (n, 2) and the facet force f8 (2,).
        """
        F13, F23, M3 = loads
        length = np.hypot(geo.R[:, 0], geo.R[:, 1])
        direction = -self.kappa[:, None] * geo.R / length[:, None]  # force on C7 per unit law force
        static = [k for k, e in enumerate(self.joint.elements) if e.initial_force == "static"]
        forces = np.zeros((self.n, 2))
        for k, e in enumerate(self.joint.elements):
            if k not in static:
                forces[k] = e.initial_force * direction[k]
        arm = geo.r2 - geo.r22

        def moment(a, f):
            return a[..., 0] * f[..., 1] - a[..., 1] * f[..., 0]

        cols = [np.array([*direction[k], moment(arm[k], direction[k])]) for k in static]
        cols.append(np.array([*geo.normal, moment(geo.C - geo.r22, geo.normal)]))
        rhs = -np.array([F13 + forces[:, 0].sum(), F23 + forces[:, 1].sum(),
                         M3 + moment(arm, forces).sum()])
        mat = np.column_stack(cols)
        if abs(np.linalg.det(mat)) < 1e-14 * np.abs(mat).max() ** 3:
            raise InputError("elements[].initial_force",
                             "static elements and facet normal that can balance C7 (the 3x3 section 5.1 "
                             "system is singular)", None)
        solution = np.linalg.solve(mat, rhs)
        for k, value in zip(static, solution[:2], strict=False):
            forces[k] = value * direction[k]
        return forces, solution[2] * geo.normal

    def _reference_from_forces(self, geo: Geometry, forces) -> np.ndarray:
        """Reference vectors I_j for which the law at zero velocity gives ``forces`` (MODEL.md §8.4), each element
        in its own model."""
        ch = self.channels
        vectors = np.empty((self.n, 2))
        c, a = ch.comp, ch.axial
        p = (-self.u[c] * forces[c]).T.ravel()  # channels: x of the component elements, then y
        x = np.array([self.law.invert_static(p[i], i) for i in range(2 * len(c))])
        vectors[c] = geo.R[c] - self.u[c] * x.reshape(2, len(c)).T
        R = geo.R[a]
        length = np.hypot(R[:, 0], R[:, 1])
        p = -self.kappa[a] * np.einsum("ij,ij->i", forces[a], R) / length
        x = np.array([self.law.invert_static(p[i], ch.a.start + i) for i in range(len(a))])
        reference_length = length - self.kappa[a] * x
        vectors[a] = R * (reference_length / length)[:, None]
        return vectors

    def _explicit_reference(self, geo: Geometry) -> np.ndarray:
        vectors = np.empty((self.n, 2))
        for k, e in enumerate(self.joint.elements):
            ref = e.reference
            if ref == "zero_deflection":
                vectors[k] = geo.R[k]
            elif "I" in ref:
                vectors[k] = ref["I"]
            elif "d0" in ref:
                vectors[k] = geo.R[k] - np.asarray(ref["d0"])
            else:
                vectors[k] = geo.R[k] * ref["L0"] / np.hypot(*geo.R[k])
        return vectors

    # -- element forces from deflections (used for initial guesses and output) ------------------
    def law_deflections(self, d):
        """Law deflections of every channel from deflection vectors d (n, 2) (§5a, §5b)."""
        c, a = self.channels.comp, self.channels.axial
        R = self.I[a] + d[a]
        return np.concatenate([(self.u[c] * d[c]).T.ravel(), self.kappa[a] * (np.hypot(R[:, 0], R[:, 1]) - self.L0[a])])

    def law_forces(self, d, v) -> np.ndarray:
        """Element forces on C7 (n, 2) from deflections d (n, 2) and channel velocities v."""
        return self.forces_from_law(d, self.law.evaluate(self.law_deflections(d), v)[0])

    def forces_from_law(self, d, P) -> np.ndarray:
        """Element forces on C7 (n, 2) from deflections d (n, 2) and the law forces P of every channel
        (§5a: ``f_ji = −u_ji P_ji``; §5b: ``f_j = −kappa_j P_j R_j/|R_j|``)."""
        ch = self.channels
        c, a = ch.comp, ch.axial
        f = np.empty((self.n, 2), dtype=np.result_type(d, P, float))
        f[c] = -self.u[c] * P[:ch.a.start].reshape(2, len(c)).T
        R = self.I[a] + d[a]
        f[a] = -(self.kappa[a] * P[ch.a] / np.hypot(R[:, 0], R[:, 1]))[:, None] * R
        return f

    def state_vector(self, geo: Geometry, forces, f8) -> np.ndarray:
        """Assemble z (Table 2.1 order) from a configuration and forces; T1 reactions follow."""
        lay = self.layout
        z = np.empty(lay.size)
        z[lay.X23], z[lay.Y23] = geo.c1
        z[lay.X32], z[lay.Y32] = geo.c2
        z[lay.GAMMA] = geo.gamma
        z[lay.dx] = geo.R[:, 0] - self.I[:, 0]
        z[lay.dy] = geo.R[:, 1] - self.I[:, 1]
        z[lay.fx] = np.append(forces[:, 0], f8[0])
        z[lay.fy] = np.append(forces[:, 1], f8[1])
        z[lay.F12] = z[lay.fx].sum()
        z[lay.F22] = z[lay.fy].sum()
        z[lay.M2] = float(np.sum(self.P1[:, 0] * forces[:, 1] - self.P1[:, 1] * forces[:, 0])
                          + geo.C[0] * f8[1] - geo.C[1] * f8[0])
        z[lay.F8] = float(f8 @ geo.normal)
        return z
