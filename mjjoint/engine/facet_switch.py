"""Facets that open and close during MuJoCo's time stepping: each level's facet an exact constraint of one mode at a
time, switched between time steps at the events of docs/MODEL.md §17.1 (contact mode, ``--facet contact``).

MuJoCo's one-sided limit alone (the gap tendon's limit of :func:`mjjoint.scene.facets.contact_gap`) is a constraint
row only while the gap is violated, ``r < 0`` (computation docs, "Limit"). A pressed facet rests at the soft
constraint's violation ``r = a_u (1 − d) timeconst² dampratio²`` (modeling docs, ``solref``: a_u the unconstrained
acceleration in constraint space, d = 0.9999 the impedance, timeconst = 2·dt), 1e-12 … 1e-10 m here; as its force
fades the row leaves and rejoins the constraint set at single steps, and the force at those steps is 0 instead of tens
of newtons (the chatter of docs/VALIDATION.md §7). So a level is kept in one of two modes:

* **closed**: the equality that holds it shut (:func:`mjjoint.scene.facets.closing_equality`, the bilateral
  constraint). The facet moves exactly as the bilateral one (the same soft equality) until its compressive force
  ``−side·f`` (f the equality row's force) is below 0 at the end of a step: it opens;
* **open**: no facet row (the equality off, and the gap limit off too while the switch runs). When the gap
  (:meth:`mjjoint.engine.scene.Level.facet_gap`) is ≤ 0 and closing at the end of a step it closes, once the gap
  has been > 0 since the level opened (or, before, where it is ≤ −:data:`GAP_REARM`): at an opening the soft
  equality leaves the gap at its violation, of either sign.

**The closing impact** is the reference's (docs/MODEL.md §17.1): perfectly inelastic, frictionless,
momentum-consistent. At the switch the velocities are projected so that every active equality row (the closing
level's, the other closed levels', the followers' welds and couplings) has zero rate: ``Δv = −M⁻¹Jᵀ (J M⁻¹ Jᵀ)⁺ J v``
(M MuJoCo's mass matrix, armature included; the pseudo-inverse for the planar scene's empty out-of-plane rows). A
closing level whose gap then accelerates apart with its facet free (MuJoCo's ``J q̈`` of the gap tendon) opens
again at once (the reference's closing whose F8 would pull). The overlap of at most one step left at the switch is
the soft equality's to push out: the level stays closed for :data:`SETTLE_TIMECONSTS` time constants of its
equality, as the critically damped transient from the overlap, whose tail pulls, dies out. Without the impulse the
soft constraint took the closing over a few of its time constants and gave part of the overlap's elastic energy back
as a rebound (the physiological joint's facets bounced for 2 ms, F8 4e-2 of range off the reference).

An opening is located to one time step (its force passes through zero there, so the late switch costs second
order); a closing, whose impulse acts at once, to a :data:`CLOSING_SUBSTEPS`-th of one: a step after which a level
would close is taken again from its start in that many substeps, each followed by the switch (the same integrator,
the time at the step's end as one step leaves it). The reference's events are located to 4 machine epsilons on its
continuous extension, so the instants converge at first order in dt, at a 16th of its constant for the closings.

Every stepping of a scene goes through :func:`stepping` (the single joint's and the chain's dynamic runs,
:func:`mjjoint.engine.dynamic.run_dynamic`, and the head–neck impact, :func:`mjjoint.impact.run.step_case`): in
equality mode it is MuJoCo's ``mj_step`` of n steps in one call, in contact mode this switch.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager

import mujoco
import numpy as np

from mjjoint.engine.scene import Scene
from mjjoint.scene.facets import closing_equality

__all__ = ["CLOSING_SUBSTEPS", "GAP_REARM", "SETTLE_TIMECONSTS", "FacetSwitch", "stepping"]

GAP_REARM = 1e-9
"""[m] A level that has opened closes where its gap, closing, is ≤ 0 once it has been > 0, or ≤ −GAP_REARM before
(module docstring): at the opening the soft equality leaves the gap at its violation, ~1e-12 m of either sign, and the
force's sign change and the free gap's acceleration differ by its damping, so the gap may dip at first."""

SETTLE_TIMECONSTS = 10.0
"""After a closing that holds, a level stays closed this many of its equality's ``solref`` time constants (20 steps;
module docstring): the soft equality's critically damped transient from the overlap left at the switch,
``(1 + t/τ) e^(−t/τ)``, is below 5e-4 of its start there, and its pulling tail is not an opening (without the hold:
a spurious reopening 15 µs after the closing of ``c7t1.xml``'s facets)."""


CLOSING_SUBSTEPS = 16
"""A step after which a level would close is taken again in this many substeps (module docstring): the closing's
impulse then acts within a 16th of a step of the contact, not up to a step late, whose overlap the soft equality
pushed out as a transient the next output row still saw (the NBDL impact's C2–C3 closing: L6.F8 4.1e-3 of range
off the reference at 1e-5 s, docs/VALIDATION.md §7)."""
_STATE = mujoco.mjtState.mjSTATE_INTEGRATION


@contextmanager
def stepping(scene: Scene) -> Iterator[tuple[Callable[[int], None], list[tuple[float, int, str]]]]:
    """``(step, events)``: ``step(n)`` takes ``n`` MuJoCo steps of ``scene``, in equality mode ``mj_step`` of ``n``
    steps in one call (no Python between them), in contact mode one step at a time with the facets switched after
    each (:class:`FacetSwitch`: every facet closed on entry, the scene's contact mode restored on exit); ``events``
    the switches so far (:attr:`FacetSwitch.events`; none in equality mode)."""
    m, d = scene.model, scene.data
    if scene.facet != "contact":
        yield (lambda n: mujoco.mj_step(m, d, n)), []
        return
    switch = FacetSwitch(scene)
    switch.close_all()
    try:
        yield switch.step, switch.events
    finally:
        switch.restore()


class FacetSwitch:
    """The active set of a scene's facets in contact mode (module docstring); every facet starts closed.

    Parameters
    ----------
    scene : Scene
        A scene in facet mode ``contact``.
    """

    def __init__(self, scene: Scene):
        if scene.facet != "contact":
            raise ValueError("FacetSwitch: the scene's facet mode must be 'contact'")
        m = scene.model
        self.scene = scene
        self.eqs = np.array([closing_equality(m, lv.prefix) for lv in scene.levels], dtype=int)
        self.gaps = np.array([lv.gap for lv in scene.levels], dtype=int)
        self.sides = np.array([lv.gap_side for lv in scene.levels])
        self.targets = np.array([lv.gap_target for lv in scene.levels])
        self.closed = np.ones(len(scene.levels), dtype=bool)
        self.parted = np.zeros(len(scene.levels), dtype=bool)
        """Per open level: whether its gap has been > 0 since it opened."""
        self.settled = np.zeros(len(scene.levels))
        """Per level the time [s] from which a closed level may open (after a closing: its transient's end)."""
        self.switches = 0
        """Openings and closings so far."""
        self.events: list[tuple[float, int, str]] = []
        """Every switch so far: ``(time [s] at the end of its step, level (0-based), "opens" or "closes")``."""

    def close_all(self) -> None:
        """Every facet closed (the start: every facet pressed at rest)."""
        self.closed[:] = True
        self._apply()

    def restore(self) -> None:
        """The scene's contact mode as :func:`mjjoint.scene.facets.apply_facet_mode` leaves it (the closing equalities
        off, the limits on), whatever the levels' modes now."""
        self.scene.data.eq_active[self.eqs] = 0
        self.scene.model.tendon_limited[self.gaps] = 1

    def _apply(self) -> None:
        m, d = self.scene.model, self.scene.data
        d.eq_active[self.eqs] = self.closed
        m.tendon_limited[self.gaps] = 0

    def compression(self) -> np.ndarray:
        """Per level the closing equality's compressive force (−side·f, its row's ``efc_force``) in the data's
        constraint set; NaN where the level is open."""
        d = self.scene.data
        n = d.nefc
        rows = np.flatnonzero(d.efc_type[:n] == mujoco.mjtConstraint.mjCNSTR_EQUALITY)
        out = np.full(len(self.eqs), np.nan)
        ids = d.efc_id[rows]
        for k, eq in enumerate(self.eqs):
            hit = rows[ids == eq]
            if hit.size:
                out[k] = -self.sides[k] * float(d.efc_force[hit[0]])
        return out

    def _gap(self) -> np.ndarray:
        d = self.scene.data
        return self.sides * (self.targets - d.ten_length[self.gaps])

    def _closing(self, gap: np.ndarray) -> np.ndarray:
        """Per level: open, its gap closing and at or past the contact (module docstring)."""
        meeting = self.sides * self.scene.data.ten_velocity[self.gaps] > 0.0  # the gap's rate < 0
        return ~self.closed & meeting & ((self.parted & (gap <= 0.0)) | (gap <= -GAP_REARM))

    def update(self) -> bool:
        """Switch the levels whose event has come (module docstring) from the data after a step; whether any did."""
        d = self.scene.data
        gap = self._gap()
        force = self.compression()
        opening = self.closed & (force < 0.0) & (d.time >= self.settled)
        self.parted |= ~self.closed & (gap > 0.0)
        closing = self._closing(gap)
        self.parted[opening] = False
        if not (opening.any() or closing.any()):
            return False
        self.closed = (self.closed & ~opening) | closing
        self.switches += int(opening.sum() + closing.sum())
        self.events += [(float(d.time), int(k), "opens" if opening[k] else "closes")
                        for k in np.flatnonzero(opening | closing)]
        self._apply()
        if closing.any():
            self._closing_impact(closing)
        return True

    def _closing_impact(self, closing: np.ndarray) -> None:
        """The closing of the levels ``closing`` (just switched closed; module docstring): the inelastic impulse,
        then those that separate at once opened again, the others held for :data:`SETTLE_TIMECONSTS`."""
        m, d = self.scene.model, self.scene.data
        _, jac, inv_jt, gram = self._equality_rows()
        d.qvel[:] -= inv_jt.T @ np.linalg.lstsq(gram, jac @ d.qvel, rcond=None)[0]
        self.closed[closing] = False  # each closing level free: does its gap accelerate apart?
        self._apply()
        mujoco.mj_forward(m, d)
        apart = -self.sides * (_tendon_jacobian(m, d, self.gaps) @ d.qacc) > 0.0
        for k in np.flatnonzero(closing):
            if apart[k]:
                self.switches += 1
                self.events.append((float(d.time), int(k), "opens"))
            else:
                self.closed[k] = True
                self.settled[k] = d.time + SETTLE_TIMECONSTS * float(m.eq_solref[self.eqs[k], 0])
        self._apply()

    def _equality_rows(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """At the data's state (forwarded here): the active equality rows' indices, their Jacobian J, ``(M⁻¹ Jᵀ)ᵀ``
        and ``J M⁻¹ Jᵀ`` (rank-deficient in a planar scene: empty out-of-plane rows)."""
        m, d = self.scene.model, self.scene.data
        mujoco.mj_forward(m, d)
        n = d.nefc
        rows = np.flatnonzero(d.efc_type[:n] == mujoco.mjtConstraint.mjCNSTR_EQUALITY)
        jac = d.efc_J.reshape(n, m.nv)[rows]
        inv_jt = np.empty_like(jac)
        mujoco.mj_solveM(m, d, inv_jt, jac)
        return rows, jac, inv_jt, jac @ inv_jt.T

    def step(self, n: int) -> None:
        """``n`` MuJoCo steps of the scene, the facets switched after each; a step after which a level would close
        taken again in :data:`CLOSING_SUBSTEPS` substeps (module docstring)."""
        m, d = self.scene.model, self.scene.data
        start = np.empty(mujoco.mj_stateSize(m, _STATE))
        for _ in range(n):
            if self.closed.all():  # nothing can close: no step to take again
                mujoco.mj_step(m, d)
                self.update()
                continue
            mujoco.mj_getState(m, d, start, _STATE)
            mujoco.mj_step(m, d)
            if self._closing(self._gap()).any():
                end = d.time
                mujoco.mj_setState(m, d, start, _STATE)
                self._substeps(end)
            else:
                self.update()

    def _substeps(self, end: float) -> None:
        """The step from the data's state to the time ``end`` in :data:`CLOSING_SUBSTEPS` substeps, the facets switched
        after each; the model's time step is given back."""
        m, d = self.scene.model, self.scene.data
        dt = m.opt.timestep
        m.opt.timestep = dt / CLOSING_SUBSTEPS
        try:
            for _ in range(CLOSING_SUBSTEPS):
                mujoco.mj_step(m, d)
                self.update()
        finally:
            m.opt.timestep = dt
        d.time = end


def _tendon_jacobian(m: mujoco.MjModel, d: mujoco.MjData, tendons: np.ndarray) -> np.ndarray:
    """The dense rows (len(tendons), nv) of MuJoCo's sparse tendon Jacobian ``ten_J``."""
    out = np.zeros((len(tendons), m.nv))
    for row, i in enumerate(tendons):
        a, nnz = m.ten_J_rowadr[i], m.ten_J_rownnz[i]
        out[row, m.ten_J_colind[a:a + nnz]] = d.ten_J[a:a + nnz]
    return out
