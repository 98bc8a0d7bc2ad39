"""Unilateral facets: contact lost and regained (quasi-static, velocity term off).

The paper's facet constraint (eqs 2.2–2.4) is bilateral: F8 may come out negative, the facets then pull
(MODEL.md §6 lets it, and the range checks warn). This module solves a load history with a **one-sided**
facet instead, by an active set per load step:

* **closed** (in contact): the reduced six-unknown system (:mod:`.reduced`); accepted when F8 ≥ 0;
* **open** (separated): C7 has three unknowns ``(O3x, O3y, γ)`` and three equilibrium equations with
  F8 = 0 (moments about the inertial origin, as :mod:`.reduced`); accepted when the facets do not
  overlap: the signed gap (C7's facet curve above T1's, in the T1 facet frame, sampled over
  :data:`GAP_SAMPLES` points of C7's curve around the last contact point) is ≥ 0;
* a closed step whose F8 would be negative opens; an open step whose facets would overlap closes.

Row 0 is the section 5.1 state (closed). Only the velocity-free quasi-static problem is handled: a history
with the velocity term raises :class:`~.errors.InputError`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import root

from .curves import FacetRangeError
from .errors import InputError
from .io import Loads
from .joint import Joint, frame_matrix
from .model import SolverModel
from .reduced import RESIDUAL_TOL, ReducedSystem
from .step import StepInput

GAP_SAMPLES = 801


def _cross(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


class OpenSystem:
    """C7's equilibrium with the facets apart (F8 = 0): unknowns ``p = (O3x, O3y, γ)``."""

    def __init__(self, reduced: ReducedSystem):
        self.reduced = reduced
        self.model = reduced.model
        self.p_scale = reduced.q_scale[:3]
        self.r_scale = reduced.r_scale[3:]

    def residual(self, p, step: StepInput) -> np.ndarray:
        m = self.model
        o3, gamma = p[:2], p[2]
        M = frame_matrix(m.alpha, gamma, m.joint.trig)
        r2 = o3 + m.P2 @ M.T
        forces, _ = self.reduced.element_forces(r2 - m.P1, step)
        F13, F23, M3 = step.loads
        load = np.array([F13, F23])
        force = forces.sum(axis=0) + load
        moment = M3 + _cross(r2, forces).sum() + _cross(o3 + M @ m.p22, load)
        return np.array([force[0], force[1], moment])

    def gap(self, p, x32_centre: float, half_width: float) -> tuple[float, float]:
        """Smallest signed gap between the facets and the C7 curve abscissa where it occurs."""
        m = self.model
        M = frame_matrix(m.alpha, p[2], m.joint.trig)
        xs = np.linspace(x32_centre - half_width, x32_centre + half_width, GAP_SAMPLES)
        best = (np.inf, x32_centre)
        for x32 in xs:
            try:
                f2 = self.reduced.c7.derivatives(x32)[0]
                u, w = m.A.T @ (p[:2] + M @ np.array([x32, f2]) - m.p12)
                g = w - self.reduced.t1.derivatives(u)[0]
            except FacetRangeError:
                continue
            if g < best[0]:
                best = (float(g), float(x32))
        return best

    def solve(self, p_guess, step: StepInput):
        p_guess = np.asarray(p_guess, dtype=float)

        def scaled(xi):
            return self.residual(p_guess + self.p_scale * xi, step) / self.r_scale

        sol = root(scaled, np.zeros(3), method="hybr", options={"xtol": 1e-14})
        p = p_guess + self.p_scale * sol.x
        res = float(np.abs(self.residual(p, step) / self.r_scale).max())
        return p, bool(np.isfinite(res) and res < RESIDUAL_TOL), res


@dataclass
class UnilateralHistory:
    """γ, F8 and the contact state per solved step; ``failure`` says where and why it stopped."""

    gamma: list[float] = field(default_factory=list)
    F8: list[float] = field(default_factory=list)
    open: list[bool] = field(default_factory=list)
    failure: str | None = None


def solve_unilateral_history(joint: Joint, loads: Loads) -> UnilateralHistory:
    """Solve ``loads`` with one-sided facets (module docstring)."""
    if joint.law_form != "off":
        raise InputError("velocity", "the velocity term off (unilateral facets are quasi-static only)",
                         joint.law_form)
    model = SolverModel(joint, loads.row(0))
    reduced = ReducedSystem(model)
    opened = OpenSystem(reduced)
    zero = np.zeros(model.law.a.shape[0])
    half_width = 0.5 * float(np.abs(model.P1).max())
    q = reduced.q_from_z(model.z0)
    out = UnilateralHistory()
    is_open = False
    for k in range(len(loads)):
        step = StepInput(loads.row(k), 0.0, zero, zero)
        if not is_open:
            q_new, record = reduced.solve(q, step)
            if record.converged and (q_new[5] >= 0.0 or k == 0):
                q = q_new
            else:
                p, ok, res = opened.solve(q[:3], step)
                if not ok:
                    closed = f"F8 = {q_new[5]:.6g} < 0" if record.converged else record.reason
                    out.failure = (f"load step {k}: the closed state failed ({closed}) and the open (separated) "
                                   f"state did not converge (residual {res:.3e})")
                    return out
                is_open, q = True, np.concatenate([p, q[3:5], [0.0]])
        else:
            p, ok, res = opened.solve(q[:3], step)
            g, x32 = opened.gap(p, q[4], half_width) if ok else (-np.inf, q[4])
            if ok and g >= 0.0:
                q = np.concatenate([p, q[3:5], [0.0]])
            else:
                q_new, record = reduced.solve(np.concatenate([q[:3], [q[3], x32, 0.0]]), step)
                if not (record.converged and q_new[5] >= 0.0):
                    out.failure = f"load step {k}: neither the open nor the closed state is consistent"
                    return out
                is_open, q = False, q_new
        out.gamma.append(float(q[2]))
        out.F8.append(float(q[5]))
        out.open.append(is_open)
    return out
