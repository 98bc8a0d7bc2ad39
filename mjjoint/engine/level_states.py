"""Every level's MODEL.md §11 quantities at once: :class:`Scene.states <mjjoint.engine.scene.Scene.states>`'s
arithmetic over arrays of levels and elements instead of a few dozen small numpy operations per level.

:class:`LevelStack` holds, stacked over a scene's levels, what the quantities need that does not change during a run
(the bodies, sites and dofs each level reads, its frame angles α and home γ, its facet circles' radii and branches,
its elements' sites, plugin slots and unit vectors), and :meth:`LevelStack.states` evaluates them from a forwarded
state into one :class:`LevelStates`. The arithmetic is the per-level one: the transposed 2×2 rotations
and the two-term dot products written out element by element in the order of the matrix products they replace (the
same roundings), the products whose BLAS kernel rounds otherwise (a rotation times a vector, the elements' rows
times their frame) kept as matrix products per level, the angles' trigonometry by :mod:`math` per level; the values
are those of the per-level evaluation to the bit (``tests/engine/test_level_states.py``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from mjjoint.engine import state as tissue
from mjjoint.model.geometry import Circle, osculating_circle, rot
from mjjoint.scene import params
from mjjoint.scene.facets import FOLLOWER_X23, FOLLOWER_X32, FOLLOWER_Y23, FOLLOWER_Y32

__all__ = ["LevelStack", "LevelStates"]


@dataclass
class LevelStates:
    """The quantities of :class:`mjjoint.engine.scene.State` for every level, stacked: per level (``n``) the scalars
    and 2-vectors, per element (``E``, the levels' elements bottom-up, level ``k``'s at ``bounds[k]:bounds[k + 1]``)
    the element rows. SI, level-frame components."""

    x23: np.ndarray
    y23: np.ndarray
    x32: np.ndarray
    y32: np.ndarray
    gamma: np.ndarray
    F8: np.ndarray
    o3: np.ndarray  # (n, 2)
    contact: np.ndarray  # (n, 2)
    deflection: np.ndarray  # (E, 2) law deflections (component) or (E, 1) (axial)
    vector: np.ndarray  # (E, 2) R_j
    forces: np.ndarray  # (E, 2) element forces on the superior body
    law_forces: np.ndarray  # (E, 2) or (E, 1)
    bounds: tuple[int, ...]

    @classmethod
    def of(cls, states: Sequence) -> LevelStates:
        """The per-level :class:`~mjjoint.engine.scene.State` objects ``states`` stacked."""
        sizes = np.cumsum([0] + [len(s.forces) for s in states])
        return cls(*(np.array([getattr(s, k) for s in states]) for k in ("x23", "y23", "x32", "y32", "gamma", "F8")),
                   np.array([s.o3 for s in states]), np.array([s.contact for s in states]),
                   *(np.concatenate([getattr(s, k) for s in states]) for k in
                     ("deflection", "vector", "forces", "law_forces")), tuple(int(b) for b in sizes))


class LevelStack:
    """A scene's levels' fixed ids and constants, stacked (module docstring).

    Parameters
    ----------
    levels : list of :class:`~mjjoint.engine.scene.Level`
        Bottom-up.
    facet : {"equality", "contact"}
        The scene's facet mode.
    """

    def __init__(self, levels: Sequence, facet: str):
        self.levels, self.facet = list(levels), facet
        self.component = levels[0].component
        if any(lv.component != self.component for lv in levels):
            raise params.SceneError("levels with two deflections per element (an element of the component model) "
                                    "and levels with one: give every level's elements the same models (MODEL.md §11)")
        self.axial = np.concatenate([lv.axial for lv in levels])
        ints = {k: np.array([getattr(lv, k) for lv in levels], dtype=int)
                for k in ("frame_body", "body", "rot_qpos", "t1c", "c7c")}
        self.frame_body, self.body, self.rot_qpos, self.t1c, self.c7c = ints.values()
        self.dof_x = np.array([lv.dofs[0] for lv in levels], dtype=int)
        self.dof_z = np.array([lv.dofs[1] for lv in levels], dtype=int)
        self.gamma0 = np.array([lv.joint.gamma for lv in levels])
        self.alpha = [lv.joint.alpha for lv in levels]
        self.cos_a = [math.cos(a) for a in self.alpha]
        self.sin_a = [math.sin(a) for a in self.alpha]
        self.rot_a = np.array([rot(a) for a in self.alpha])
        self.p12 = [np.array(lv.joint.t1_facet_origin, dtype=float) for lv in levels]
        radii = [_radii(lv.joint) for lv in levels]
        self.sr1 = [s1 * r1 for r1, s1, _, _ in radii]
        self.span = [s2 * r2 - s1 * r1 for r1, s1, r2, s2 in radii]
        self.s1 = np.array([s1 for _, s1, _, _ in radii], dtype=float)
        self.followers = [k for k, lv in enumerate(levels) if lv.follower]
        """Levels with polynomial facets: their points are the follower's common-normal points, in either mode."""
        self.circles = np.array([not lv.follower for lv in levels])
        """Levels with circular-arc facets (no follower)."""
        self.bounds = tuple(int(b) for b in np.cumsum([0] + [len(lv.tendons) for lv in levels]))
        self.equal = len(set(np.diff(self.bounds))) == 1
        """Whether every level has as many elements (their rows stack as levels × elements)."""
        self.slots = np.concatenate([lv.slots for lv in levels]).astype(int)
        self.site_a = np.concatenate([lv.site_a for lv in levels]).astype(int)
        self.site_b = np.concatenate([lv.site_b for lv in levels]).astype(int)
        rows = np.concatenate([lv.rows for lv in levels])
        self.unit = rows[:, params.U["u_x"]:params.U["u_y"] + 1]
        self.kappa = np.array([e.kappa for lv in levels for e in lv.joint.elements], dtype=float)


    def states(self, m: mujoco.MjModel, d: mujoco.MjData, qc: np.ndarray,
               law_forces: np.ndarray | None = None) -> LevelStates:
        """Every level's quantities from the current (forwarded) state (:meth:`mjjoint.engine.scene.Scene.states`):
        ``qc`` (levels, 2) the generalized force of each level's facet at its x and z dofs, ``law_forces``
        (elements, 2) from the plugin or None (evaluated here, per level)."""
        xmat, fpos = d.xmat[self.frame_body].tolist(), d.xpos[self.frame_body].tolist()
        body, t1c, c7c = d.xpos[self.body].tolist(), d.site_xpos[self.t1c].tolist(), d.site_xpos[self.c7c].tolist()
        gamma = self.gamma0 + d.qpos[self.rot_qpos]
        n = len(self.levels)
        frames, rows = [None] * n, np.empty((n, 10))  # x23, y23, x32, y32, o3, contact, n (the circles' normal)
        for k in range(n):
            mat, f = xmat[k], fpos[k]
            ang = math.atan2(mat[2], mat[0])
            cf, sf = math.cos(ang), math.sin(ang)
            frames[k] = [[cf, -sf], [sf, cf]]  # rot(ang)
            o3, c1, c2 = _local(body[k], cf, sf, f), _local(t1c[k], cf, sf, f), _local(c7c[k], cf, sf, f)
            turned = self.alpha[k] + gamma[k]
            cm, sm = math.cos(turned), math.sin(turned)
            n0, n1 = (c1[0] - c2[0]) / self.span[k], (c1[1] - c2[1]) / self.span[k]
            length = math.sqrt(n0 * n0 + n1 * n1)
            n0, n1 = n0 / length, n1 / length
            sr1 = self.sr1[k]
            contact = c1[0] + sr1 * n0, c1[1] + sr1 * n1
            ca, sa, p12 = self.cos_a[k], self.sin_a[k], self.p12[k]
            w0, w1 = contact[0] - p12[0], contact[1] - p12[1]
            x23, y23 = ca * w0 + sa * w1, -sa * w0 + ca * w1
            sr2 = sr1 + self.span[k]  # C7's point on the common normal (the T1 point while the facets touch)
            w0, w1 = c2[0] + sr2 * n0 - o3[0], c2[1] + sr2 * n1 - o3[1]
            rows[k] = (x23, y23, cm * w0 + sm * w1, -sm * w0 + cm * w1, *o3, *contact, n0, n1)
        for k in self.followers:  # the follower's common-normal points (polynomial curves; C7's is h along the normal)
            lv = self.levels[k]
            j, q = lv.joint, d.qpos[m.jnt_qposadr[lv.follower]]
            rows[k, :4] = (j.x23 + q[FOLLOWER_X23], j.t1_facet.f(j.x23) + q[FOLLOWER_Y23], j.x32 + q[FOLLOWER_X32],
                           j.c7_facet.f(j.x32) + q[FOLLOWER_Y32])
            rows[k, 6:8] = self.p12[k] + self.rot_a[k] @ rows[k, :2]
        x23, y23, x32, y32 = rows[:, :4].T.copy()
        o3, contact = rows[:, 4:6].copy(), rows[:, 6:8].copy()
        if self.facet == "contact" and self.circles.all():
            # the circles' common normal, T1's outward one: the gap's limit pushes the superior body along it
            # wherever the contact lies on the circles (T1's slope there turns it over past the arc's vertical
            # tangent)
            normal = self.s1[:, None] * rows[:, 8:10]
        else:
            slope = [lv.joint.t1_facet.f(x, 1) for lv, x in zip(self.levels, x23, strict=True)]
            tangent = np.array([[[-s], [1.0]] for s in slope])
            normal = np.matmul(self.rot_a, tangent)[:, :, 0] / np.array([math.hypot(1.0, s) for s in slope])[:, None]
            if self.facet == "contact":  # circular arcs among polynomial levels: theirs is the circles' normal
                normal[self.circles] = self.s1[self.circles, None] * rows[self.circles, 8:10]
        f8 = -qc[:, 0] * normal[:, 0] + qc[:, 1] * normal[:, 1]
        slots = tissue.slots(m, d)[self.slots]
        width = 2 if self.component else 1
        defl = slots[:, tissue.X_NOW.start:tissue.X_NOW.start + width]
        r = d.site_xpos[self.site_b] - d.site_xpos[self.site_a]
        paper = np.column_stack([-r[:, 0], r[:, 2]])
        frames = np.array(frames)
        if self.equal:  # frame.T @ R per element: the rows of each level times its frame, all levels in one product
            vectors = np.matmul(paper.reshape(n, -1, 2), frames).reshape(-1, 2)
        else:
            vectors = np.concatenate([paper[a:b] @ f for a, b, f in
                                      zip(self.bounds[:-1], self.bounds[1:], frames, strict=True)])
        if law_forces is None:
            law_f = np.concatenate([lv.law_forces(m, d, slots[a:b], defl[a:b]) for lv, a, b in
                                    zip(self.levels, self.bounds[:-1], self.bounds[1:], strict=True)])
        else:
            law_f = law_forces[:, :width]
        if self.component:
            forces = -self.unit * law_f
            a = self.axial
            if a.any():  # axial elements among component-model ones: the force along the line (MODEL.md §5b)
                va = vectors[a]
                length = np.sqrt(va[:, 0] * va[:, 0] + va[:, 1] * va[:, 1])
                forces[a] = -(self.kappa[a] * law_f[a, 0] / length)[:, None] * va
        else:
            length = np.sqrt(vectors[:, 0] * vectors[:, 0] + vectors[:, 1] * vectors[:, 1])
            forces = -(self.kappa * law_f[:, 0] / length)[:, None] * vectors
        return LevelStates(x23, y23, x32, y32, gamma, f8, o3, contact, defl.copy(), vectors, forces, law_f,
                           self.bounds)


def _local(p: list[float], cos_f: float, sin_f: float, origin: list[float]) -> tuple[float, float]:
    """``frame.T @ (from_mj(p) − from_mj(origin))`` of a level frame turned by the angle of ``cos_f``, ``sin_f``
    (``p``, ``origin``: MuJoCo vectors), in the matrix product's order."""
    w0, w1 = -p[0] - -origin[0], p[2] - origin[2]
    return cos_f * w0 + sin_f * w1, -sin_f * w0 + cos_f * w1


def _radii(joint) -> tuple[float, int, float, int]:
    """Radii and branches of a joint's facet circles (osculating circles for polynomials) at its home contact."""
    vals: list = []
    for curve, x in ((joint.t1_facet, joint.x23), (joint.c7_facet, joint.x32)):
        if isinstance(curve, Circle):
            vals += [curve.r, curve.branch]
        else:
            _, radius, branch = osculating_circle(curve, x)
            vals += [radius, branch]
    return vals[0], vals[1], vals[2], vals[3]
