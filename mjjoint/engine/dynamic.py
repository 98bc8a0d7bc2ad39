"""Dynamic runs: ``mj_step`` with C7's physical mass and the loads interpolated in time.

C7 starts at rest in the engine's own static equilibrium under load row 0
(:func:`static_start`): the positions at which MuJoCo's forward dynamics, with the
soft facet constraints of the run's time step, give zero acceleration at zero
velocity. The home (section 5.1) keyframe is the *exact* equilibrium of the massless
model with rigid constraints; under MuJoCo's soft constraints at rest with zero
violation the facet carries only part of the static force (≈ 97 % for the default
scene's weld), so a run started there rings about the static path (F8 off by ≈ 3 % of
its range in the first ms). The soft-constraint equilibrium differs from home by the
small constraint violations that let the soft constraints carry the full force
(≈ 1e-8 m here), so nothing is skipped: row 0 of a dynamic run *is* a static state of
the simulated system, and the ramp starts from rest.

The loads are the scene's load table (:mod:`mjjoint.engine.load_table`, the same table a batch steps): at every
evaluation of the forces (each of RK4's four stages included) the scene's load drive interpolates (F13, F23, M3) at
``mjData.time`` and applies them at the ``load_point`` site with the current kinematics through its own actuators
(DESIGN.md §4), so ``mj_step`` runs each load interval with no Python in the step, under every integrator, and the
user's ``qfrc_applied`` is left as it is. Each table row is recorded from a forward evaluation of the state reached,
its loads those at the row's time. The tissue plugin evaluates the velocity term from MuJoCo's velocities.
After each load row the polynomial facets' tangent-angle fits are recentred on the contact if it slid
off them (:meth:`mjjoint.engine.scene.Scene.track_tangent_fits`).

Facets in contact mode (``--facet contact``) open and close between MuJoCo's steps
(:func:`mjjoint.engine.facet_switch.stepping`, docs/MODEL.md §17.3): each facet held closed by its equality or
open on its gap limit, every facet closed at the start (the static start solves the closed scene).

The default is RK4 with dt = 5e-6 s; the facet equalities use solref (2 dt, 1), the
stiffest MuJoCo integrates stably at that dt. Against the dynamic reference
(:func:`mjjoint_reference.dynamic.dynamic.solve_dynamic`, C7's mass and inertia on the exact
contact manifold) the largest relative deviation on the default ramp (F8, component
model, dissipative velocity term) converges in dt as (docs/VALIDATION.md §8, dynamic rows):

* ``c7t1_circle.xml``, RK4: 3.4e-6, 8.5e-7, 2.2e-7, 6.7e-8 at dt = 2e-5, 1e-5, 5e-6,
  2.5e-6 (second order); semi-implicit Euler: 9.3e-5, 4.7e-5, 2.3e-5, 1.2e-5 (first order);
* ``c7t1.xml`` (the polynomial facets' follower), RK4: 1.7e-3 at 1e-5, 5.1e-4 at 5e-6.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field

import mujoco
import numpy as np

from mjjoint.engine.facet_switch import stepping
from mjjoint.engine.load_table import ARMED, fill_load_table
from mjjoint.engine.quasistatic import HazardWarning, _check_loads
from mjjoint.engine.results import History
from mjjoint.engine.scene import Scene
from mjjoint.errors import ConvergenceError, MjjointError
from mjjoint.layout import LAYOUT

__all__ = ["DEFAULT_INTEGRATOR", "DEFAULT_TIMESTEP", "EULER_TIMESTEP", "INTEGRATORS", "START_MODES", "DynamicResult",
           "instability_cause", "run_dynamic", "static_start"]

DEFAULT_TIMESTEP = 5e-6
"""MuJoCo time step of dynamic runs [s] (module docstring): the polynomial scenes' follower needs it for 1e-3 of
range against the dynamic reference (F8 1.7e-3 at 1e-5, 5.1e-4 at 5e-6 with RK4, ``c7t1.xml``)."""

EULER_TIMESTEP = 1e-5
"""The time step of semi-implicit Euler runs where no other is asked for (the native-thread batches'
default, :mod:`mjjoint.engine.dynamic_batch`); the default before RK4 (against the dynamic reference: 4.7e-5 of range
on ``c7t1_circle.xml``, 1.6e-3 on ``c7t1.xml``)."""

DEFAULT_INTEGRATOR = "RK4"
"""MuJoCo integrator of dynamic runs: 4th-order Runge–Kutta with the loads applied at every stage; on the circular
scene it converges at second order in dt (the facets' soft constraints), semi-implicit Euler at first order."""

START_MODES = ("equilibrium", "home")

INTEGRATORS = {"Euler": mujoco.mjtIntegrator.mjINT_EULER,
               "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
               "RK4": mujoco.mjtIntegrator.mjINT_RK4}


@dataclass
class DynamicResult:
    """Columns at the load-table times, and the settings used."""

    columns: dict[str, np.ndarray]
    timestep: float
    integrator: str
    steps: int
    wall_s: float
    unstable: bool
    start: str = "equilibrium"
    start_residual: float = 0.0
    """Max |M q̈| [N or N·m] at t = 0 (after :func:`static_start`, or at home)."""
    instability: str | None = None
    """Why the run was stopped (:func:`instability_cause`), when ``unstable``."""
    facet_events: list[tuple[float, int, str]] = field(default_factory=list)
    """Contact mode: every facet opening and closing, ``(t [s], level (0-based), "opens" or "closes")`` at the end of
    the step that switched it (:class:`mjjoint.engine.facet_switch.FacetSwitch`)."""


def instability_cause(scene: Scene, timestep: float, integrator: str) -> str:
    """Why a dynamic run of ``scene`` diverged: the paper's velocity form is anti-damping (MODEL.md §9);
    otherwise the step is too long for the stiffest mode (the elements' forces are explicit)."""
    o = scene.options
    if o.velocity_enabled and o.velocity_form == "x_xdot":
        return "the velocity term is anti-damping (MODEL.md §9)"
    limit = " (semi-implicit Euler needs omega*dt < 2)" if integrator == "Euler" else ""
    return (f"the time step {timestep:g} s is too long for the stiffest mode on these masses: the elements' "
            f"forces are explicit{limit}; try a shorter --timestep")


def _net_force(scene: Scene, q: np.ndarray) -> np.ndarray:
    """``M q̈`` (nv,) at positions ``q`` and zero velocity, with the scene's drives (the armed load table's loads at
    ``mjData.time``)."""
    m, d = scene.model, scene.data
    d.qpos[:] = q
    d.qvel[:] = 0.0
    mujoco.mj_forward(m, d)
    return d.qfrc_smooth + d.qfrc_constraint


def static_start(scene: Scene, table: np.ndarray, *, tol: float = 1e-8, max_iter: int = 20) -> float:
    """Put ``scene.data`` at rest in MuJoCo's own equilibrium under the load table's first row.

    Newton's method with a central-difference Jacobian on the net generalized force
    ``M q̈ = qfrc_smooth + qfrc_constraint`` over all degrees of freedom, at zero
    velocity, starting from the current positions (normally the home keyframe), with the
    table armed at its first time (its load drive applies row 0). The
    facet constraints keep the model's ``solref``/``solimp``: the result is the state
    at which the soft constraints carry the full static facet force, so a ``mj_step``
    from it stays at rest while the loads stay at row 0's.

    Parameters
    ----------
    scene : Scene
        ``scene.data`` holds the start positions.
    table : ndarray
        The scene's filled load table (:func:`mjjoint.engine.load_table.fill_load_table`); left armed.
    tol : float
        Convergence bound on ``max |M q̈|`` relative to the largest load component of row 0 (at least
        1 N or N·m); the round-off floor of the default scene is ≈ 1e-12 of it, the stall of
        Newton's method on a unilateral (contact-mode) facet ≈ 3e-9.
    max_iter : int

    Returns
    -------
    float
        The final ``max |M q̈|``; ``data`` is left forwarded at the solution, with
        ``qvel = 0``, ``time`` the table's first and ``qacc_warmstart`` the (≈ 0) ``qacc``.

    Raises
    ------
    ConvergenceError
        If Newton's method does not reach ``tol``.
    """
    m, d = scene.model, scene.data
    if m.nq != m.nv:
        raise MjjointError("static_start needs scalar joints only (nq == nv)")
    head = LAYOUT["LOAD_TABLE_HEAD"]
    levels, rows = int(table[head.index("levels")]), int(table[head.index("rows")])
    times = len(head) + len(LAYOUT["LOAD_LEVEL"]) * levels
    row0 = table[times + rows:times + rows + len(LAYOUT["LOAD_ROW"]) * levels]
    table[ARMED] = 1.0
    d.time = float(table[times])
    scale = max(1.0, float(np.max(np.abs(row0))))  # a unilateral facet's force is nonsmooth:
    _, r = _newton_at_rest(scene, d.qpos.copy(), tol * scale, max_iter)  # Newton stalls at ≈ 1e-9 of the loads
    res = float(np.max(np.abs(r)))
    if not res < tol * scale:
        raise ConvergenceError(0, f"dynamic start: no static equilibrium under the t = 0 loads: max |M qacc| = "
                                  f"{res:.3g} after {max_iter} Newton iterations (tolerance {tol:g} x the largest "
                                  f"load component {scale:.3g})")
    d.qacc_warmstart[:] = d.qacc
    return res


def _newton_at_rest(scene: Scene, q: np.ndarray, tol: float, max_iter: int) -> tuple[np.ndarray, np.ndarray]:
    """Newton's method on the net generalized force at rest; returns the positions and the force."""
    m = scene.model
    r = _net_force(scene, q)
    h = 1e-10
    for _ in range(max_iter):
        if np.max(np.abs(r)) < tol:
            break
        jac = np.empty((m.nv, m.nv))
        for k in range(m.nv):
            e = np.zeros(m.nv)
            e[k] = h
            jac[:, k] = (_net_force(scene, q + e) - _net_force(scene, q - e)) / (2 * h)
        q = q - np.linalg.solve(jac, r)
        r = _net_force(scene, q)
    return q, r


def run_dynamic(scene: Scene, loads: np.ndarray, *, timestep: float = DEFAULT_TIMESTEP,
                integrator: str = DEFAULT_INTEGRATOR, growth_limit: float = 10.0,
                start: str = "equilibrium", progress=None) -> DynamicResult:
    """Simulate the load history and sample it at the table's times.

    Parameters
    ----------
    scene : Scene
        The scene (its tissue forces: the model's plugin).
    loads : ndarray, shape (m, 1 + 3 n)
        ``t, F13, F23, M3`` in SI (a triple per moving body, bottom-up, for a chain of n levels).
    timestep : float
        MuJoCo time step [s]; the facet equalities get solref (2·timestep, 1).
    integrator : {"RK4", "Euler", "implicitfast"}
        MuJoCo's integrator (default :data:`DEFAULT_INTEGRATOR`).
    growth_limit : float
        A run whose rotation leaves ``growth_limit`` × the quasi-static scale
        (0.2 rad) or turns non-finite is stopped and flagged unstable (the hazard of
        MODEL.md §9 with the paper's velocity form), with a :class:`HazardWarning`.
    start : {"equilibrium", "home"}
        ``equilibrium`` (default): at rest in the engine's own static equilibrium
        under row 0 (:func:`static_start`). ``home``: at rest at the home keyframe
        (the rigid-constraint equilibrium; the soft constraints then ring, a
        diagnostic of what the start costs).
    progress : callable, optional
        Called with the number of load rows reached.
    """
    loads = _check_loads(loads, len(scene.levels))
    if integrator not in INTEGRATORS:
        raise ValueError(f"integrator must be one of {tuple(INTEGRATORS)}, got {integrator!r}")
    if not timestep > 0:
        raise ValueError(f"timestep must be positive, got {timestep}")
    if start not in START_MODES:
        raise ValueError(f"start must be one of {START_MODES}, got {start!r}")
    table = fill_load_table(scene, loads)
    m, d = scene.model, scene.data
    m.opt.timestep = timestep
    m.opt.integrator = INTEGRATORS[integrator]
    m.eq_solref[:, 0] = 2 * timestep
    m.tendon_solref_lim[:, 0] = 2 * timestep
    scene.reset()
    history = History(scene)
    steps = 0
    unstable, cause = False, None
    rot = np.array([level.rot_qpos for level in scene.levels])
    try:
        with stepping(scene) as (step, events):  # contact mode: every facet closed at the start, switched
            if start == "equilibrium":  # arms the table at its first time: MuJoCo's clock runs on the table's times
                start_residual = static_start(scene, table)
            else:
                table[ARMED], d.time = 1.0, loads[0, 0]
                start_residual = float(np.max(np.abs(_net_force(scene, d.qpos.copy()))))
            history.add(float(loads[0, 0]), loads[0, 1:], scene.states())
            wall0 = time.perf_counter()
            for k in range(1, len(loads)):
                n = max(1, round((loads[k, 0] - loads[k - 1, 0]) / timestep))
                m.opt.timestep = (loads[k, 0] - loads[k - 1, 0]) / n
                step(n)  # the load drive applies the table at every stage of every step
                steps += n
                if not _row_done(scene, loads, k, rot, growth_limit, timestep, integrator, history, progress):
                    unstable = True
                    cause = instability_cause(scene, timestep, integrator)
                    break
                scene.track_tangent_fits()  # between load rows: recentre the tangent fits the contact slid off
    finally:
        table[ARMED] = 0.0
        m.opt.timestep = timestep
    return DynamicResult(history.columns(), timestep, integrator, steps, time.perf_counter() - wall0,
                         unstable, start, start_residual, cause if unstable else None, list(events))


def _row_done(scene: Scene, loads: np.ndarray, k: int, rot: np.ndarray, growth_limit: float, timestep: float,
              integrator: str, history: History, progress) -> bool:
    """Record load row ``k`` reached; False (with a :class:`HazardWarning`) if the run diverged."""
    m, d = scene.model, scene.data
    diverged = d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > 0  # MuJoCo reset the state
    if diverged or not np.all(np.isfinite(d.qpos[rot])) or np.abs(d.qpos[rot]).max() > 0.2 * growth_limit:
        worst = np.abs(d.qpos[rot]).max()
        warnings.warn(f"dynamic run unstable by t = {loads[k, 0]:.4g} s (rotation {worst:.3g} rad): "
                      f"{instability_cause(scene, timestep, integrator)}", HazardWarning, stacklevel=3)
        return False
    mujoco.mj_forward(m, d)
    history.add(float(loads[k, 0]), loads[k, 1:], scene.states())
    if progress is not None:
        progress(k + 1)
    return True
