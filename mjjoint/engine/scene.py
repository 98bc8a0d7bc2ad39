"""A loaded scene with its physics options: the engine's one object per scene.

:class:`Scene` loads an MJCF scene (or takes a compiled model), exports its joint
description (or, for a chain scene, its chain description, docs/CHAIN.md), configures
the element model, velocity form, slack rule and facet mode of every level
(:mod:`mjjoint.scene.configure`, :mod:`mjjoint.scene.facets`). The tissue forces are the model's
own: every scene declares the engine plugin ``mjjoint.tissue`` (:mod:`mjjoint.native`), which
reads the configured parameters from the model at every evaluation.
It also turns a MuJoCo state into the quantities of MODEL.md §11 per level
(:meth:`Scene.states`), in the level's frame (the inertial frame for a single joint).

A single joint is one :class:`Level` (prefix ``""``, moving body ``C7``); a chain of n
levels is n of them (prefixes ``L1_`` … , moving bodies named after the vertebrae).
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, replace

import mujoco
import numpy as np

from mjjoint.engine import state as tissue
from mjjoint.engine.level_states import LevelStack, LevelStates
from mjjoint.law.tissue import TissueLawSet
from mjjoint.model.geometry import from_mj, rot, to_mj
from mjjoint.model.joint import Joint, initial_state, parse_joint
from mjjoint.native import PLUGIN, element_laws, has_plugin
from mjjoint.scene import params
from mjjoint.scene.chain import Chain, level_wrenches, parse_chain
from mjjoint.scene.configure import Options, configure
from mjjoint.scene.export import export_chain, export_joint
from mjjoint.scene.facets import (
    FACET_MODES,
    FIT_HALF_RANGE,
    FOLLOWER_JOINTS,
    FOLLOWER_X23,
    FOLLOWER_X32,
    apply_facet_mode,
    contact_gap,
    facet_equalities,
    recentre_tangent_fits,
)
from mjjoint.scene.params import SceneError

__all__ = ["TANGENT_REFIT_SHIFT", "Level", "Scene", "State"]

_EQUALITY = int(mujoco.mjtConstraint.mjCNSTR_EQUALITY)
_LIMIT_TENDON = int(mujoco.mjtConstraint.mjCNSTR_LIMIT_TENDON)

TANGENT_REFIT_SHIFT = 0.1 * FIT_HALF_RANGE
"""How far [m] the contact may slide from the centre of the follower's tangent-angle fits before a
quasi-static step recentres them (within it the fit's error is far below its ±FIT_HALF_RANGE maximum)."""


@dataclass
class State:
    """Engine quantities of one level at one instant (MODEL.md §11 names), SI, level-frame components."""

    x23: float
    y23: float
    x32: float
    y32: float
    gamma: float
    F8: float
    o3: np.ndarray
    contact: np.ndarray
    deflection: np.ndarray  # (n, 2) law deflections (component) or (n, 1) (axial)
    vector: np.ndarray  # (n, 2) R_j
    forces: np.ndarray  # (n, 2) element forces on C7
    law_forces: np.ndarray  # (n, 2) or (n, 1)




class Level:
    """One joint level of a scene: its joint, element rows, MuJoCo ids and state.

    Parameters
    ----------
    model : mujoco.MjModel
        The compiled scene (configured by this constructor).
    joint : Joint
        The level's joint as the scene states it; the run's ``options`` are applied.
    options : Options
    loads0 : (F13, F23, M3)
        The level's section 5.1 loads in its level frame.
    prefix, superior, name : str
        Name prefix of its objects, its moving body, its name (chains).
    slots : list of int
        Its element tendons' slots in the tissue plugin's state (rank among all element tendons,
        :mod:`mjjoint.engine.state`).
    """

    def __init__(self, model: mujoco.MjModel, joint: Joint, options: Options, loads0: tuple[float, float, float],
                 *, prefix: str, superior: str, name: str, slots: list[int]):
        m = model
        self.prefix, self.superior, self.name, self.slots = prefix, superior, name, slots
        self.joint_as_built = joint
        self.joint: Joint = replace(joint, element_model=options.element_model,
                                    velocity_enabled=options.velocity_enabled,
                                    velocity_form=options.velocity_form, slack=options.slack)
        self.models = self.joint.element_models
        """Every element's element model (its own where it states one, else the run's; MODEL.md §11)."""
        self.component = "component" in self.models
        """Whether the level's deflections are two per element (its component-model elements' x and y components; an
        axial element's deflection is then the first, the second unused)."""
        self.axial = np.array([mdl == "axial" for mdl in self.models], dtype=bool)
        self.rows = configure(m, self.joint, options, loads0, prefix)
        self.references = initial_state(self.joint, loads0).reference
        self.body = m.body(superior).id
        self.frame_body = m.body_parentid[self.body]
        self.load_site = m.site(f"{prefix}load_point").id
        self.tendons = params.level_tendons(m, prefix)
        self.dofs = [m.jnt_dofadr[m.joint(f"{superior}_{k}").id] for k in ("x", "z", "rot")]
        self.rot_qpos = m.jnt_qposadr[m.joint(f"{superior}_rot").id]
        self.gap, self.gap_target, self.gap_side = contact_gap(m, prefix)
        follower = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"{superior}_follower") >= 0
        self.follower = [m.joint(f"{prefix}facet_{k}").id for k in FOLLOWER_JOINTS] if follower else []
        """The follower's joints (polynomial facets), :data:`mjjoint.scene.facets.FOLLOWER_JOINTS`' order."""
        self.equalities = facet_equalities(m, prefix)
        self.tangent_fits = [m.equality(f"{prefix}facet_{k}").id for k in ("t1", "c7")] if follower else []
        self.tangent_fits0 = m.eq_data[self.tangent_fits].copy()
        self.tangent_centre = np.zeros(2)
        self.t1c = m.site(f"{prefix}t1_facet_centre").id
        self.c7c = m.site(f"{prefix}c7_facet_centre").id
        self.site_a = np.array([m.wrap_objid[m.tendon_adr[t]] for t in self.tendons], dtype=int)
        self.site_b = np.array([m.wrap_objid[m.tendon_adr[t] + m.tendon_num[t] - 1] for t in self.tendons], dtype=int)
        elements = self.joint.elements
        self.eq21 = np.array([i for i, e in enumerate(elements) if e.law is None], dtype=int)
        """The elements that follow Eq 2.1 (their rank in the level)."""
        self.failure = [(i, e.law) for i, e in enumerate(elements) if e.law is not None]
        """The elements that follow the law through failure (MODEL.md §18; axial) and their laws."""
        laws = [self.joint.law(elements[i]) for i in self.eq21]
        width = 2 if self.component else 1
        self.eq_channels = np.zeros((len(elements), width), dtype=bool)
        """The Eq 2.1 channels among the level's deflections (elements, width): both of a component-model element,
        the first of an axial one; a law through failure is none."""
        self.eq_channels[self.eq21, 0] = True
        if width == 2:
            self.eq_channels[self.eq21, 1] = ~self.axial[self.eq21]
        self.laws = TissueLawSet.from_laws([law for i, law in zip(self.eq21, laws, strict=True)
                                            for _ in range(int(self.eq_channels[i].sum()))])
        """The Eq 2.1 elements' laws, one channel per law deflection (two per element in the component model),
        :attr:`eq_channels` in row-major order."""

    def track_tangent_fits(self, m: mujoco.MjModel, d: mujoco.MjData) -> bool:
        """Recentre the follower's tangent-angle fits on the current contact when it has slid more than
        :data:`TANGENT_REFIT_SHIFT` from their centre (:func:`mjjoint.scene.facets.recentre_tangent_fits`);
        whether it did. Polynomial facets only."""
        if not self.tangent_fits:
            return False
        q = d.qpos[m.jnt_qposadr[self.follower]]
        u = np.array([q[FOLLOWER_X23], q[FOLLOWER_X32]])
        if np.max(np.abs(u - self.tangent_centre)) <= TANGENT_REFIT_SHIFT:
            return False
        recentre_tangent_fits(m, self.joint_as_built, u[0], u[1], self.prefix)
        self.tangent_centre = u
        return True

    def facet_gap(self, d: mujoco.MjData) -> float:
        """The facet's gap [m] in state ``d`` (forwarded), ``side (target − length)`` of its contact tendon
        (:func:`mjjoint.scene.facets.contact_gap`): a follower's h, the curves' signed distance along their common
        normal; of circular arcs the circles' separation along their centre line, ``σ (target − |c1 − c2|)``.
        > 0 open, ≤ 0 closed (the soft constraint's small violation)."""
        return self.gap_side * (self.gap_target - float(d.ten_length[self.gap]))

    def reset_tangent_fits(self, m: mujoco.MjModel) -> None:
        """The tangent-angle fits as built (about the initial contact)."""
        if self.tangent_fits:
            m.eq_data[self.tangent_fits] = self.tangent_fits0
            self.tangent_centre = np.zeros(2)

    def frame(self, d: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """Origin (inertial) and rotation (2×2) of the level frame now."""
        mat = d.xmat[self.frame_body].reshape(3, 3)
        return from_mj(d.xpos[self.frame_body]), rot(math.atan2(mat[0, 2], mat[0, 0]))

    def law_forces(self, m: mujoco.MjModel, d: mujoco.MjData, slots: np.ndarray, defl: np.ndarray) -> np.ndarray:
        """This level's law forces (elements, 2) or (elements, 1) at the deflections ``defl`` of its plugin ``slots``,
        evaluated here (Eq 2.1 from the deflection rates, the law through failure at the damage state the plugin
        carries, its x_max; MODEL.md §5, §18): the plugin's own evaluation is :func:`mjjoint.native.element_laws`."""
        j = self.joint
        rate = self._rates(m, d, slots, defl)
        law_f = np.zeros(defl.shape)
        eq = self.eq_channels
        law_f[eq] = self.laws.evaluate(defl[eq], rate[eq])[0]
        for i, law in self.failure:
            strain = rate[i, 0] / self.rows[i, params.U["L0"]] if j.velocity_enabled else 0.0
            law_f[i, 0] = float(law.force(defl[i, 0], slots[i, tissue.X_MAX], strain))
        return law_f

    def _rates(self, m: mujoco.MjModel, d: mujoco.MjData, slots: np.ndarray, defl: np.ndarray) -> np.ndarray:
        qs = tissue.quasistatic(m, d)
        if qs[tissue.MODE] == 1.0 and qs[tissue.DT] > 0:
            prev = slots[:, tissue.X_PREV.start:tissue.X_PREV.start + defl.shape[1]]
            return (defl - prev) / qs[tissue.DT]
        return self._dynamic_rates(m, d, defl)

    def _dynamic_rates(self, m: mujoco.MjModel, d: mujoco.MjData, defl: np.ndarray) -> np.ndarray:
        """Deflection rates from the MuJoCo velocities (dynamic mode), as the tissue plugin has them."""
        u = self.rows
        axial = (u[:, params.U["kappa"]] * d.ten_velocity[self.tendons])[:, None]
        if not self.component:
            return axial
        n = len(self.tendons)
        rdot, omega = np.empty((n, 3)), np.empty((n, 3))
        jac_a, jac_ar, jac_b = np.zeros((3, m.nv)), np.zeros((3, m.nv)), np.zeros((3, m.nv))
        for i in range(n):
            mujoco.mj_jacSite(m, d, jac_a, jac_ar, self.site_a[i])
            mujoco.mj_jacSite(m, d, jac_b, None, self.site_b[i])
            rdot[i], omega[i] = (jac_b - jac_a) @ d.qvel, jac_ar @ d.qvel
        r = d.site_xpos[self.site_b] - d.site_xpos[self.site_a]
        mat = d.site_xmat[self.site_a].reshape(n, 3, 3)
        axes = np.stack([-mat[:, :, 0], mat[:, :, 2]], axis=1)  # (n, 2, 3): paper x = −site X, paper y = site Z
        rate = np.einsum("nkc,nc->nk", axes, rdot) + np.einsum("nc,nkc->nk", omega, _cross3(axes, r[:, None, :]))
        rate = u[:, params.U["u_x"]:params.U["u_y"] + 1] * rate
        rate[self.axial] = np.column_stack([axial[self.axial, 0], np.zeros(int(self.axial.sum()))])
        return rate


class Scene:
    """An mjjoint scene ready to run: a single joint or a chain of vertebrae.

    Parameters
    ----------
    source : str or mujoco.MjModel
        Path of an MJCF scene, or a compiled scene model (copied).
    options : Options, optional
        Physics options; default: the ones the scene states.
    facet : {"equality", "contact"}
        Facet mode (:mod:`mjjoint.scene.facets`).
    loads0 : array, optional
        SI loads of row 0 (the section 5.1 state): (F13, F23, M3), for a chain one such
        row per moving vertebra, bottom-up (shape (n, 3)); default: the scene's
        ``mjjoint_loads0``.

    Attributes
    ----------
    levels : list of Level
        One for a single joint, bottom-up for a chain.
    chain : Chain or None
        The chain description (SI) of a chain scene.
    loads0 : tuple or ndarray
        Row-0 loads: (F13, F23, M3) of a single joint; (n, 3) for a chain.

    Raises
    ------
    SceneError
        If the model is not a valid mjjoint scene (names what is missing), or declares no
        ``mjjoint.tissue`` plugin (a scene written before the plugin: its tissue would be inert).
    NativeBuildError
        If the compiled library is missing or was built for another mujoco.
    """

    def __init__(self, source: str | mujoco.MjModel, *, options: Options | None = None,
                 facet: str = "equality", loads0: np.ndarray | tuple[float, float, float] | None = None):
        if isinstance(source, mujoco.MjModel):
            model = copy.copy(source)
        else:
            try:
                model = mujoco.MjModel.from_xml_path(str(source))
            except ValueError as exc:
                raise SceneError(f"{source}: MuJoCo cannot load the scene: {exc}") from None
        self.model = model
        if facet not in FACET_MODES:
            raise SceneError(f"facet mode must be one of {FACET_MODES}, got {facet!r}")
        self.facet = facet
        n = params.chain_levels(model)
        self.chain: Chain | None = None if n is None else parse_chain(export_chain(model))
        built = [parse_joint(export_joint(model))] if n is None else list(self.chain.levels)
        if not has_plugin(model):
            raise SceneError(f"{'the model' if isinstance(source, mujoco.MjModel) else source}: declares no {PLUGIN} "
                             "engine plugin, so MuJoCo would run it without its tissue forces; regenerate it "
                             "with this mjjoint (it writes <extension><plugin plugin=\"mjjoint.tissue\">)")
        self.options = options or Options.of(built[0])
        raw = params.numeric(model, "mjjoint_loads0", 3 * len(built)) if loads0 is None else loads0
        rows = np.array(raw, dtype=float).reshape(len(built), 3)
        self.loads0 = tuple(float(v) for v in rows[0]) if self.chain is None else rows
        wrenches = [self.loads0] if self.chain is None else level_wrenches(self.chain, rows)
        tendons = params.element_tendons(model)
        self.levels: list[Level] = []
        for k, (joint, wrench) in enumerate(zip(built, wrenches, strict=True)):
            prefix = "" if n is None else params.level_prefix(k + 1)
            superior = "C7" if n is None else self.chain.vertebrae[k + 1]
            name = "" if n is None else self.chain.level_names[k]
            slots = [tendons.index(t) for t in params.level_tendons(model, prefix)]
            self.levels.append(Level(model, joint, self.options, wrench, prefix=prefix, superior=superior,
                                     name=name, slots=slots))
            apply_facet_mode(model, facet, prefix)
        model.opt.jacobian = mujoco.mjtJacobian.mjJAC_DENSE
        self.data = mujoco.MjData(model)
        self._stack = LevelStack(self.levels, facet)
        self._eq_level = np.full(model.neq, -1)
        self._gap_level = np.full(model.ntendon, -1)
        for k, level in reversed(list(enumerate(self.levels))):  # the first level that names an object wins
            self._eq_level[level.equalities] = k
            self._gap_level[level.gap] = k

    @property
    def joint(self) -> Joint:
        """The joint of a single-joint scene (the bottom level of a chain) with the run's options."""
        return self.levels[0].joint

    @property
    def c7(self) -> int:
        """Body id of the moving body of a single joint (the bottom level's of a chain)."""
        return self.levels[0].body

    def exported(self) -> dict:
        """The description the reference must solve (this scene with these options): a joint, or a chain."""
        return export_joint(self.model) if self.chain is None else export_chain(self.model)

    def reset(self) -> None:
        """Home state (section 5.1), zero velocity, dynamic velocity mode (``mj_resetData`` resets the tissue
        plugin's state: :mod:`mjjoint.engine.state`)."""
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.model.key("home").id)
        for level in self.levels:
            level.reset_tangent_fits(self.model)

    def track_tangent_fits(self) -> bool:
        """Recentre every level's tangent-angle fits that the contact has slid away from (polynomial
        facets, either mode; :meth:`Level.track_tangent_fits`); whether any was. The caller re-solves the step."""
        moved = [level.track_tangent_fits(self.model, self.data) for level in self.levels]
        return any(moved)

    # -- loads
    def load_force(self, loads: np.ndarray) -> np.ndarray:
        """Generalized force (nv,) of the loads at the load sites (current kinematics).

        ``loads``: (F13, F23, M3), inertial, per moving body, bottom-up (shape (3,) or (n, 3)).
        """
        d = self.data
        out = np.zeros(self.model.nv)
        loads = np.reshape(loads, (len(self.levels), 3))
        for k in np.flatnonzero(np.any(loads != 0.0, axis=1)):
            f13, f23, m3 = loads[k]
            level = self.levels[k]
            mujoco.mj_applyFT(self.model, d, to_mj((f13, f23)), np.array([0.0, m3, 0.0]),
                              d.site_xpos[level.load_site], level.body, out)
        return out

    # -- output
    def constraint_forces(self, jac: np.ndarray, lam: np.ndarray, rows: np.ndarray) -> list[np.ndarray]:
        """Per level, the generalized force (nv,) of its facet: ``Jᵀλ`` over the rows of that level.

        ``rows`` holds the level index of every row of ``jac`` (and entry of ``lam``).
        """
        return [jac[rows == k].T @ lam[rows == k] for k in range(len(self.levels))]

    def efc_levels(self) -> np.ndarray:
        """Level index of every active constraint row of ``data`` (−1: none of the facets')."""
        d = self.data
        n = d.nefc
        types, ids = d.efc_type[:n], d.efc_id[:n]
        out = np.full(n, -1)
        equality = types == _EQUALITY
        out[equality] = self._eq_level[ids[equality]]
        gap = types == _LIMIT_TENDON
        out[gap] = self._gap_level[ids[gap]]
        return out

    def level_states(self, constraint_forces: list[np.ndarray] | None = None, *,
                     native_laws: bool = False) -> LevelStates:
        """MODEL.md §11 quantities of every level from the current (forwarded) MuJoCo state, stacked over the levels
        (:mod:`mjjoint.engine.level_states`: one evaluation for all of them).

        ``constraint_forces`` (per level, (nv,)) are the generalized facet forces Jᵀλ
        (quasi-static solves); by default from MuJoCo's own ``efc_force`` (dynamic runs, :meth:`_facet_forces`).
        ``native_laws``: the elements' law forces from the plugin in one call (:func:`mjjoint.native.element_laws`,
        the forces it applies; equal to this module's own evaluation, :meth:`Level.law_forces`, to rounding, and
        several times faster).
        """
        m, d, stack = self.model, self.data, self._stack
        if constraint_forces is not None:
            qc = np.array([[q[dx], q[dz]] for q, dx, dz in zip(constraint_forces, stack.dof_x, stack.dof_z,
                                                               strict=True)])
        else:
            qc = self._facet_forces()
        laws = element_laws(m, d, stack.slots.size)[stack.slots] if native_laws else None
        return stack.states(m, d, qc, laws)

    def _facet_forces(self) -> np.ndarray:
        """Per level the generalized force of its facet constraint (MuJoCo's ``efc_force``) at its x and z dofs,
        (levels, 2): Jᵀλ over the level's rows (:meth:`constraint_forces`); a level with one row (or none), as
        every level of an equality-facet run, is its row's J × λ, taken for all levels at once (the same product)."""
        m, d, stack = self.model, self.data, self._stack
        rows = self.efc_levels()
        jac = d.efc_J.reshape(d.nefc, m.nv)
        mine = rows[rows >= 0].tolist()
        if len(set(mine)) < len(mine):  # a level with several rows
            return np.array([[q[dx], q[dz]] for q, dx, dz in zip(self.constraint_forces(jac, d.efc_force, rows),
                                                                 stack.dof_x, stack.dof_z, strict=True)])
        qc = np.zeros((len(self.levels), 2))
        at = np.flatnonzero(rows >= 0)
        k = rows[at]
        qc[k, 0] = jac[at, stack.dof_x[k]] * d.efc_force[at]
        qc[k, 1] = jac[at, stack.dof_z[k]] * d.efc_force[at]
        return qc

    def states(self, constraint_forces: list[np.ndarray] | None = None, *, native_laws: bool = False) -> list[State]:
        """:meth:`level_states` per level (bottom-up), as one :class:`State` each."""
        s = self.level_states(constraint_forces, native_laws=native_laws)
        return [State(float(s.x23[k]), float(s.y23[k]), float(s.x32[k]), float(s.y32[k]), float(s.gamma[k]),
                      float(s.F8[k]), s.o3[k], s.contact[k], s.deflection[a:b], s.vector[a:b], s.forces[a:b],
                      s.law_forces[a:b])
                for k, (a, b) in enumerate(zip(s.bounds[:-1], s.bounds[1:], strict=True))]

    def state(self, constraint_force: np.ndarray | None = None) -> State:
        """The state of a single-joint scene (:meth:`states`; ``constraint_force``: its Jᵀλ, (nv,))."""
        return self.states(None if constraint_force is None else [constraint_force])[0]


def _cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``numpy.cross`` of 3-vectors on the last axis (broadcast), with its arithmetic, without its per-call cost."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)
