"""The static start of an impact run: the head–neck scene at rest under gravity with T1 held.

The run starts in MuJoCo's own equilibrium ``M q̈ = qfrc_smooth + qfrc_constraint = 0`` on the neck's and the head's
degrees of freedom, found by Newton's method from the scene's home (the section 5.1 state under the head's static
wrench), the same way whatever the run's time step:

* **a fixed constraint softness.** The facet constraints (equalities and the facet-gap tendon limits) are solved at
  :data:`START_TIMECONST` (MuJoCo's ``solref`` time constant; its safety clamp to 2 × the time step is off for the
  solve, which integrates nothing); then, where the run's ``solref`` (2 × its time step) differs, Newton's method
  goes on from there at the run's softness, so that the run starts at rest in its own constraints, in the
  equilibrium the fixed softness selected (at the default step the two are the same). Before, the start used the
  run's softness, and on the physiological neck
  Newton's path from home, which passes near several equilibria, ended in a different one at each step (C0–C2
  −12.0° at 1e-5 s, −16.3° at 5e-6 s), although the facets' violation at rest is only ≈ 1e-11 m: the start now
  takes the same path at every step (tested);
* **a capped step.** Each Newton step is scaled down so that no position moves more than :data:`MAX_STEP` in one
  iteration (the shipped scenes' steps stay below it: their path is plain Newton's method, tested bit for bit);
  on the physiological neck with its two-joint upper neck the uncapped steps leave for the folded chain;
* **a continuation from home** where that Newton's method does not converge (:func:`_continued`): the residual less
  ``(1 − s)`` times its value at home, zero at home, solved at s = 1/4, 2/4, …, 1 (then in 8, 16, 32 steps), each
  solution the next one's start. Measured on the physiological neck before its capsules with every P.L.L. on its
  law through failure (docs/CHAIN.md §9): Newton from home wandered (its residual 30 … 9e4 N over 30 iterations;
  the laws are slack 0.02–0.06 mm below home) and the continuation in 4 steps rested (with the capsules Newton
  converges there; a Newton held to 5 iterations on the shipped neck needs the continuation: a test); on the
  shipped neck, whose plain Newton converges and is kept bit for bit, the continuation in 4 steps lands in the
  same rest state (positions 2.9e-15 apart);
* **a stability check.** The smallest eigenvalue of ``M⁻¹ K`` at the start (K = −∂(M q̈)/∂q by central
  differences) is the square of the slowest free vibration's angular frequency; a negative one means the start is
  an unstable equilibrium (the physiological neck's −12.0°: ω² = −4.95 s⁻²; its stable one, −16.3°, is not reached
  from home by this method), which the run reports (:class:`StaticStart`, the impact run's warnings);
* **unilateral facets** (a scene in facet mode ``contact``: each facet-gap tendon limited, no equality). At rest
  every facet is closed and pressed (F8 > 0), and a closed, pressed limit constraint acts exactly as the facet's
  tendon equality does at the same violation (the same ``solref`` and ``solimp``): the start is solved, and its
  stiffness taken, with the facets bilateral (:func:`bilateral_facets`), and every F8 checked > 0: the run holds a
  closed facet by that equality (:class:`mjjoint.engine.facet_switch.FacetSwitch`). Newton's method on the limits
  themselves does not converge: the facets' violation at rest (≈ 1e-11 m) is smaller than the Jacobian's difference
  step, which then switches the limits off and on. A facet that pulls at rest (it would open before the pulse) is
  refused.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import mujoco
import numpy as np

from mjjoint.engine.scene import Scene
from mjjoint.errors import ConvergenceError

__all__ = ["START_TIMECONST", "StaticStart", "bilateral_facets", "set_softness", "solve_static_start"]

START_TIMECONST = 2e-5
"""``solref`` time constant [s] of the facet constraints while the static start is solved (2 × the default time
step, :data:`mjjoint.impact.run.DEFAULT_TIMESTEP`, so that a default run's constraints never change)."""

_H = 1e-9  # central-difference step of the Jacobian [m or rad]


@dataclass(frozen=True)
class StaticStart:
    """The rest state found: its residual ``max |M q̈|`` [N or N m] and the slowest mode's ``ω²`` [1/s²]
    (negative: an unstable equilibrium)."""

    residual: float
    omega2_min: float

    @property
    def stable(self) -> bool:
        return self.omega2_min > 0.0


def _jacobian(net: Callable[[np.ndarray], np.ndarray], q: np.ndarray, free: np.ndarray) -> np.ndarray:
    """``∂ net / ∂ q`` on the ``free`` degrees of freedom (central differences)."""
    jac = np.empty((free.size, free.size))
    for k, i in enumerate(free):
        e = np.zeros(q.size)
        e[i] = _H
        jac[:, k] = (net(q + e) - net(q - e)) / (2 * _H)
    return jac


@contextmanager
def bilateral_facets(scene: Scene) -> Iterator[None]:
    """Within the block, every facet of ``scene`` is its tendon equality (bilateral) whatever its facet mode; the
    scene's own constraints (equalities active, tendon limits) are restored after it. A no-op in equality mode."""
    m, d = scene.model, scene.data
    if scene.facet == "equality":
        yield
        return
    gaps = [level.gap for level in scene.levels]
    eqs = [i for level in scene.levels for i in level.equalities]
    active, limited = d.eq_active[eqs].copy(), m.tendon_limited[gaps].copy()
    try:
        d.eq_active[eqs] = 1
        m.tendon_limited[gaps] = 0
        yield
    finally:
        d.eq_active[eqs] = active
        m.tendon_limited[gaps] = limited


def _pressed_at_rest(scene: Scene, pressed: list[float]) -> None:
    """The bilateral start (its facet forces ``pressed``, per level) for a run with unilateral facets: every facet
    pressed (F8 > 0). The run holds a closed facet by its equality (:class:`mjjoint.engine.facet_switch.FacetSwitch`),
    so the bilateral rest state is its rest state.

    Raises
    ------
    ConvergenceError
        Naming the level whose facet would open at rest.
    """
    for level, f8 in zip(scene.levels, pressed, strict=True):
        if not f8 > 0.0:
            raise ConvergenceError(0, f"impact start with unilateral facets (facet mode contact): the facet of "
                                      f"{level.name or 'the joint'} carries F8 = {f8:.4g} N at rest with its "
                                      f"facets bilateral (it pulls), so it would be open before the pulse; a start "
                                      f"with an open facet is not supported (run with facet mode equality)")


def set_softness(m: mujoco.MjModel, timeconst: float) -> None:
    """Set the facet constraints' ``solref`` time constant [s] (the equalities' and the tendon limits')."""
    m.eq_solref[:, 0] = timeconst
    m.tendon_solref_lim[:, 0] = timeconst


MAX_STEP = 0.02
"""Largest change [m or rad] of any position in one Newton step (:func:`_line_search`)."""


def _line_search(net: Callable, q: np.ndarray, free: np.ndarray, step: np.ndarray,
                 r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The Newton step ``step`` from ``q``, scaled down to at most :data:`MAX_STEP` in any position."""
    trial = q.copy()
    trial[free] -= step * min(1.0, MAX_STEP / float(np.max(np.abs(step))))
    return trial, net(trial)


def _newton(net: Callable[[np.ndarray], np.ndarray], q: np.ndarray, free: np.ndarray, tol: float, max_iter: int,
            timeconst: float) -> tuple[np.ndarray, np.ndarray]:
    """Newton's method on ``net`` from ``q``, each step capped (:func:`_line_search`), until ``max |net| < tol`` or
    ``max_iter`` iterations: the last iterate and its residual.

    Raises
    ------
    ConvergenceError
        At a singular Jacobian (naming the iteration and the facets' ``solref`` ``timeconst``).
    """
    r = net(q)
    for iteration in range(max_iter):
        if np.max(np.abs(r)) < tol:
            break
        try:
            step = np.linalg.solve(_jacobian(net, q, free), r)
        except np.linalg.LinAlgError as exc:
            raise ConvergenceError(0, f"impact start: Newton iteration {iteration + 1} (facet solref "
                                      f"{timeconst:g} s): the Jacobian of the net forces is singular "
                                      f"({exc}); max |M qacc| = {np.max(np.abs(r)):.3g}") from exc
        q, r = _line_search(net, q, free, step, r)
    return q, r


START_CONTINUATION = (2, 3, 4, 5)
"""The continuation from home (:func:`_continued`) in ``2**k`` steps, ``k`` taken in turn until one converges."""


def _continued(net: Callable[[np.ndarray], np.ndarray], home: np.ndarray, free: np.ndarray, tol: float,
               max_iter: int, timeconst: float) -> tuple[np.ndarray, np.ndarray] | None:
    """The rest state by continuation from ``home`` where Newton's method from it does not converge: the residual
    ``net(q) − (1 − s) net(home)``, zero at home for s = 0 and the equations of rest for s = 1, solved by
    :func:`_newton` at s = 1/n, 2/n, …, 1, each solution the next one's start, for n = 2**k of
    :data:`START_CONTINUATION` in turn. Returns the first converged rest state and its residual (None if none
    converges: the caller keeps its own last iterate)."""
    r0 = net(home)
    for k in START_CONTINUATION:
        q, parts = home, 2 ** k
        for i in range(1, parts + 1):
            offset = (1.0 - i / parts) * r0

            def shifted(x: np.ndarray, offset: np.ndarray = offset) -> np.ndarray:
                return net(x) - offset

            q, r = _newton(shifted, q, free, tol, max_iter, timeconst)
            if not np.max(np.abs(r)) < tol:
                break
        else:
            return q, r
    return None


def solve_static_start(scene: Scene, free: np.ndarray, apply: Callable | None, scale: float, run_timeconst: float, *,
                       tol: float = 1e-8, max_iter: int = 30) -> StaticStart:
    """Put ``scene.data`` at rest on the degrees of freedom ``free`` (the others held): Newton's method from its
    current positions (home) with the facet constraints at :data:`START_TIMECONST` (where it does not converge, the
    continuation from home, :func:`_continued`), then, where the run's
    softness differs, Newton's method again from there at ``run_timeconst`` (the same equilibrium, moved by the
    softness alone, so that the run starts at rest). Unilateral facets (``scene.facet == "contact"``) are solved
    bilateral and then checked closed and pressed in the contact constraints (module docstring).

    Parameters
    ----------
    scene : Scene
    free : ndarray of int
        The free degrees of freedom (all but T1's driven joints).
    apply : callable or None
        ``apply(model, data)`` sets applied forces at rest (``qfrc_applied``, beside the scene's drives: the impact
        run's upper-neck hinges are armed in their plugin state, :mod:`mjjoint.scene.drives`); None: none.
    scale : float
        Force scale [N] (the head's weight): the bound on ``max |M q̈|`` is ``tol × max(1, scale)``.
    run_timeconst : float
        The run's constraint ``solref`` time constant [s] (2 × its time step); the model keeps it.
    tol : float
    max_iter : int

    Returns
    -------
    StaticStart
        ``data`` is left forwarded at the solution with ``qvel = 0`` and ``qacc_warmstart`` its (≈ 0) ``qacc``.

    Raises
    ------
    ConvergenceError
        If neither Newton's method nor the continuation from home (:func:`_continued`) reaches the bound, or at a
        singular Jacobian (the message names the iteration), or (unilateral facets) a facet pulls at rest.
    """
    m, d = scene.model, scene.data
    tol = tol * max(1.0, scale)
    flags = m.opt.disableflags
    m.opt.disableflags = flags | mujoco.mjtDisableBit.mjDSBL_REFSAFE

    def net(q: np.ndarray) -> np.ndarray:
        d.qpos[:] = q
        d.qvel[:] = 0.0
        if apply is not None:
            mujoco.mj_fwdPosition(m, d)
            apply(m, d)
        mujoco.mj_forward(m, d)
        return (d.qfrc_smooth + d.qfrc_constraint)[free].copy()

    try:
        q = d.qpos.copy()
        with bilateral_facets(scene):
            home = q
            for timeconst in dict.fromkeys((START_TIMECONST, run_timeconst)):
                set_softness(m, timeconst)
                q, r = _newton(net, q, free, tol, max_iter, timeconst)
                how = f"{max_iter} Newton iterations"
                if not np.max(np.abs(r)) < tol and timeconst == START_TIMECONST:
                    q, r = _continued(net, home, free, tol, max_iter, timeconst) or (q, r)
                    how += f", nor by continuation from home in up to {2 ** START_CONTINUATION[-1]} steps"
                res = float(np.max(np.abs(r)))
                if not res < tol:
                    raise ConvergenceError(0, f"impact start: no static equilibrium under gravity with T1 held "
                                              f"(facet solref {timeconst:g} s): max |M qacc| = {res:.3g} after "
                                              f"{how}")
            stiffness = -_jacobian(net, q, free)
            if scene.facet != "equality":
                net(q)
                pressed = [state.F8 for state in scene.states()]  # the bilateral facets' forces at rest
        if scene.facet != "equality":
            _pressed_at_rest(scene, pressed)
        net(q)
        mass = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, mass)
        omega2 = float(np.min(np.linalg.eigvals(np.linalg.solve(mass[np.ix_(free, free)], stiffness)).real))
        d.qacc_warmstart[:] = d.qacc
    finally:
        m.opt.disableflags = flags
    return StaticStart(res, omega2)
