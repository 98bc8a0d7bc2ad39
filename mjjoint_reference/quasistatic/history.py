"""Quasi-static time stepping over a load history (MODEL.md §9) and its result table."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConvergenceError
from ..formats.io import Loads, write_csv_atomic
from ..joint.curves import FacetRangeError
from ..joint.joint import Joint, frame_matrix
from ..joint.model import SolverModel
from .full import FullSystem
from .hazard import Hazard, analyse
from .reduced import ReducedSystem
from .step import SolveRecord, StepInput

SOLVERS = ("full", "reduced")

#: Beyond this rotation the small-angle form (sin γ ≈ γ, cos γ ≈ 1) errs by > 0.4 % (γ²/2).
SMALL_ANGLE_LIMIT_DEG = 5.0

#: The hazard of a step that did not converge.
UNKNOWN_HAZARD = Hazard(math.nan, math.nan, math.nan)


@dataclass
class StepResult:
    """One converged (or failed) load step."""

    z: np.ndarray
    law: dict
    record: SolveRecord
    hazard: Hazard
    wall_s: float
    open: bool = False
    """Unilateral facets (:mod:`.unilateral`): the facets were apart at this step (F8 = 0)."""


@dataclass
class History:
    """The solution of one load history.

    Attributes
    ----------
    model : SolverModel
    loads : Loads
    solver : str
    steps : list of StepResult
        One per computed load row; on failure the last one is the failing step.
    failure : ConvergenceError or None
    warnings : list of str
        Departures from the model's range (first occurrence of each kind).
    """

    model: SolverModel
    loads: Loads
    solver: str
    steps: list[StepResult] = field(default_factory=list)
    failure: ConvergenceError | None = None
    warnings: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return self.failure is None

    @property
    def columns(self) -> dict[str, np.ndarray]:
        """The result table (MODEL.md §11 result CSV columns, plus diagnostics)."""
        return result_columns(self)

    def convergence_log(self) -> list[dict]:
        """The solver's record of every step: iterations, max |residual| and relative step per
        iteration, line-search factors, and why it stopped."""
        return [{"step": k, "t": float(self.loads.t[k]), "converged": st.record.converged,
                 "reason": st.record.reason, "iterations": st.record.iterations,
                 "residual_inf": st.record.residual_inf, "step_rel": st.record.step_rel,
                 "damping": st.record.damping} for k, st in enumerate(self.steps)]

    def write_csv(self, path) -> None:
        """Write the result CSV completely or not at all."""
        j = self.model.joint
        comments = [f"mjjoint reference solver ({self.solver}); units {j.units}",
                    f"element_model {j.element_model}, trig {j.trig}, velocity {j.law_form} "
                    f"({j.velocity_scheme}), slack {str(j.slack).lower()}"]
        if self.failure is not None:
            comments.append(str(self.failure))
        write_csv_atomic(path, self.columns, comments)


def _step_input(model: SolverModel, loads: Loads, k: int, xs: list[np.ndarray]) -> StepInput:
    return velocity_input(model.joint, model.law.a.shape[0], loads.t, k, xs, loads.row(k))


def velocity_input(joint: Joint, channels: int, t, k: int, xs: list[np.ndarray], loads) -> StepInput:
    """The :class:`StepInput` of load step ``k`` (MODEL.md §9), for ``channels`` law channels.

    Parameters
    ----------
    joint : Joint
        Whose velocity options (form, scheme) apply.
    channels : int
        Number of law channels.
    t : ndarray
        The load times.
    k : int
        The step (0 = the static state, no velocity).
    xs : list of ndarray
        Law deflections of the converged earlier steps.
    loads : object
        The step's loads, stored in ``StepInput.loads`` (``(F13, F23, M3)`` for one joint).
    """
    zero = np.zeros(channels)
    if k == 0 or joint.law_form == "off":
        return StepInput(loads, 0.0, zero, zero)
    if joint.velocity_scheme == "implicit":
        return StepInput(loads, 1.0 / (t[k] - t[k - 1]), xs[-1], zero)
    if k == 1:
        return StepInput(loads, 0.0, zero, zero)
    return StepInput(loads, 0.0, zero, (xs[-1] - xs[-2]) / (t[k - 1] - t[k - 2]))


def extrapolated_guess(z0, zs: list[np.ndarray], t) -> np.ndarray:
    """Newton's initial guess: the previous states extrapolated to ``t[-1]`` (Lagrange, up to
    quadratic)."""
    if not zs:
        return z0
    points = min(len(zs), 3)
    past = t[-1 - points:-1]
    guess = np.zeros_like(zs[-1])
    for i in range(points):
        weight = 1.0
        for j in range(points):
            if j != i:
                weight *= (t[-1] - past[j]) / (past[i] - past[j])
        guess += weight * zs[len(zs) - points + i]
    return guess


def step_guesses(z0, zs: list[np.ndarray], t, failing: bool) -> list[np.ndarray]:
    """Newton's initial guesses for the step at ``t[-1]``, in the order they are tried (the next one where a solve
    does not converge). Eq 2.1 laws: the extrapolation (:func:`extrapolated_guess`), then the last state. A law through
    failure (``failing``) softens past its peak, so one load may have several equilibria: the last converged state
    first, which keeps Newton on its branch where an extrapolation could jump to another, then the extrapolation,
    where an element's slack kink stops the first (MODEL.md §18.1)."""
    extrapolated = extrapolated_guess(z0, zs, t)
    if zs and failing:
        return [zs[-1], extrapolated]
    return [extrapolated] + (zs[-1:] if len(zs) >= 2 else [])


#: Halvings of a load step's increment the continuation may take (:func:`continued_solve`): down to 1/64 of it.
CONTINUATION_HALVINGS = 6


def continued_solve(full: FullSystem, z_from: np.ndarray, loads_from: tuple[float, ...], loads_to: tuple[float, ...],
                    channels: int, halvings: int = CONTINUATION_HALVINGS):
    """The equilibrium at ``loads_to`` reached from the equilibrium ``z_from`` of ``loads_from`` through the
    increment's midpoint, for a step Newton's method does not take directly (no velocity term, MODEL.md §9): the
    midpoint's equilibrium first, then ``loads_to`` from it, each leg by Newton's method directly or, where that
    does not converge, itself so continued (at most ``halvings`` halvings in all).

    The equations solved are those of ``loads_to`` alone (the damage state is the last committed one; nothing of the
    midpoint is kept): the continuation only brings Newton's initial guess nearer, along the load path.

    Returns
    -------
    (z, record, jacobian, law) as :meth:`FullSystem.solve` (of the last solve; not converged: of the leg that
    failed) and the number of Newton solves taken.
    """
    mid = tuple(0.5 * (a + b) for a, b in zip(loads_from, loads_to, strict=True))
    *first, solves = _leg(full, z_from, loads_from, mid, channels, halvings - 1)
    if not first[1].converged:
        return (*first, solves)
    *second, more = _leg(full, first[0], mid, loads_to, channels, halvings - 1)
    return (*second, solves + more)


def _leg(full: FullSystem, z_from: np.ndarray, loads_from: tuple[float, ...], loads_to: tuple[float, ...],
         channels: int, halvings: int):
    """One leg of :func:`continued_solve`: Newton's method at ``loads_to`` from ``z_from``, continued where it does
    not converge and ``halvings`` remain; returns as :func:`continued_solve`."""
    zero = np.zeros(channels)
    z, record, jac, law = full.solve(z_from, StepInput(loads_to, 0.0, zero, zero))
    if record.converged or halvings == 0:
        return z, record, jac, law, 1
    *continued, solves = continued_solve(full, z_from, loads_from, loads_to, channels, halvings)
    return (*continued, solves + 1)


def solve_bilateral(joint: Joint, loads: Loads, solver: str = "full", *, model: SolverModel | None = None,
                    progress=None) -> History:
    """Solve every load step of ``loads`` (row 0 = the static initial state) with the paper's bilateral facet.

    Parameters and result as :func:`~.solve.solve_history`, which chooses this or the unilateral solve
    from the joint's ``facet_contact``.
    """
    if solver not in SOLVERS:
        raise ValueError(f"solver must be one of {SOLVERS}, got {solver!r}")
    model = model or SolverModel(joint, loads.row(0))
    full = FullSystem(model)
    reduced = ReducedSystem(model) if solver == "reduced" else None
    history = History(model, loads, solver)
    xs: list[np.ndarray] = []
    zs: list[np.ndarray] = []
    jacobians, weights = [], []
    model.law.reset_damage()
    for k in range(len(loads)):
        step = _step_input(model, loads, k, xs)
        start = time.perf_counter()
        if reduced is None:
            for guess in step_guesses(model.z0, zs, loads.t[:k + 1], bool(model.law.failing)):
                z, record, jac, law = full.solve(guess, step)
                if record.converged:
                    break
            if not record.converged and zs and joint.law_form == "off":  # no rate term: continue in the load
                z_c, rec_c, jac_c, law_c, solves = continued_solve(full, zs[-1], loads.row(k - 1), loads.row(k),
                                                                   model.law.a.shape[0])
                if rec_c.converged:
                    rec_c.reason = f"converged (continued in the load: {solves} solves from step {k - 1}'s state)"
                    z, record, jac, law = z_c, rec_c, jac_c, law_c
        else:
            q, record = reduced.solve(reduced.q_from_z(model.z0 if k == 0 else zs[-1]), step)
            z, law = reduced.state(q, step)
            jac = full.evaluate(z, step)[1] if record.converged else None
        if law is None:  # the solver never reached a point on both facet curves
            law = {key: np.full(model.law.a.shape[0], np.nan) for key in ("x", "P", "dP_dx", "dP_dv")}
        history.steps.append(StepResult(z, law, record, UNKNOWN_HAZARD, time.perf_counter() - start))
        if progress is not None:
            progress(k + 1)
        if not record.converged:
            history.failure = ConvergenceError(k, float(loads.t[k]), record.reason)
            break
        xs.append(np.asarray(law["x"], dtype=float))
        model.law.commit(xs[-1])  # the converged step's deflections enter the damage state (MODEL.md §18)
        zs.append(z)
        jacobians.append(jac)
        weights.append(step.w)
    if zs:
        hazards = analyse(model, np.array(zs), np.array([s.law["dP_dv"] for s in history.steps[:len(zs)]]),
                          np.array(jacobians), np.array(weights))
        for st, hz in zip(history.steps, hazards, strict=False):
            st.hazard = hz
    history.warnings = range_warnings(history)
    return history


def channel_flags(model: SolverModel, x) -> tuple[np.ndarray, np.ndarray]:
    """Per channel: off the rising branch (while carrying load), outside the tested range."""
    law = model.law
    above = x > law.hi
    if law.slack:
        off_branch = above
    else:
        off_branch = above | (x < law.lo)
    untested = (x < model.tested_lo) | (x > model.tested_hi)
    return off_branch, untested


#: Damping (force·time/length) in N·s/m per unit of each system: the hazard is stated in one unit whatever the
#: joint's (1 lb·s/in = 4.4482216152605 N / 0.0254 m; exact).
_DAMPING_TO_SI = {"lb-in-s": 4.4482216152605 / 0.0254, "N-m-s": 1.0}


def _unit_names(model: SolverModel) -> tuple[str, str]:
    """Length and force unit names of the joint's unit system, for messages."""
    return ("in", "lb") if model.joint.units == "lb-in-s" else ("m", "N")


class RangeNote(str):
    """One line of :func:`range_warnings` (it is the line) that also carries its numbers.

    Attributes
    ----------
    kind : str
        ``"off_branch"``, ``"untested"``, ``"facet_tension"``, ``"small_angle"``, ``"damping"`` or ``"growth"``.
    subject : str
        What leaves its range (a law channel's name such as ``posterior_longitudinal_ligament.y``, ``F8``,
        ``gamma``, ``damping matrix``, ``rate problem``), with a chain level's prefix.
    time : float
        The first time it happens [s].
    value, limit : float
        The value there and the limit it passes.
    unit : str
        The unit of ``value`` and ``limit``.
    count, steps : int or None
        At how many of how many judged steps (None for the hazard, judged once).
    """

    def __new__(cls, text: str, *, kind: str, subject: str, time: float, value: float, limit: float, unit: str,
                count: int | None = None, steps: int | None = None) -> RangeNote:
        note = super().__new__(cls, text)
        note.kind, note.subject, note.unit = kind, subject, unit
        note.time, note.value, note.limit = float(time), float(value), float(limit)
        note.count, note.steps = count, steps
        return note

    def __reduce__(self):
        return (_range_note, (str(self), self.as_dict()))

    def as_dict(self) -> dict:
        """``{"text", "kind", "subject", "time", "value", "limit", "unit", "count", "steps"}`` (JSON-ready)."""
        return {"text": str(self), "kind": self.kind, "subject": self.subject, "time": self.time,
                "value": self.value, "limit": self.limit, "unit": self.unit, "count": self.count,
                "steps": self.steps}


def _range_note(text: str, fields: dict) -> RangeNote:
    return RangeNote(text, **{k: v for k, v in fields.items() if k != "text"})


def _nearer(value: float, lo: float, hi: float) -> float:
    """The end of ``[lo, hi]`` that ``value`` passes."""
    return lo if value < lo else hi


def level_range_warnings(model: SolverModel, t: np.ndarray, x: np.ndarray, f8: np.ndarray, gamma: np.ndarray,
                         prefix: str = "") -> list[str]:
    """Each kind of departure from one joint's range, once per channel: where it first happens (the
    value and the limit) and at how many of the steps.

    Parameters
    ----------
    model : SolverModel
        The joint (a chain's level model for a chain).
    t, x, f8, gamma : arrays
        Per converged step: time, law deflections (steps × channels), facet force, rotation [rad].
    prefix : str
        Put before every line (a chain's level name).
    """
    law = model.law
    length, force = _unit_names(model)
    n = len(t)
    if n == 0:
        return []
    flags = [channel_flags(model, xk) for xk in x]
    off = np.array([f[0] for f in flags]).reshape(n, -1)
    untested = np.array([f[1] for f in flags]).reshape(n, -1)
    gamma_deg = np.degrees(gamma)
    # (hit per step, text at step k, (kind, subject, value, limit, unit) at step k)
    # a range's two ends are judged apart (one note per end and channel): a channel below its lower end from the
    # start still gets its own note where it later passes the upper end
    below = x < np.asarray(law.lo)
    kinds = [(off[:, c] & (below[:, c] if side else ~below[:, c]),
              lambda k, c=c: f"{law.names[c]} deflection {x[k, c]:.6g} {length} is off the rising "
              f"branch [{law.lo[c]:.6g}, {law.hi[c]:.6g}] {length} of its law (MODEL.md §5c)",
              lambda k, c=c: ("off_branch", law.names[c], x[k, c], _nearer(x[k, c], law.lo[c], law.hi[c]), length))
             for c in range(off.shape[1]) for side in (True, False)]
    below = x < np.asarray(model.tested_lo)
    kinds += [(untested[:, c] & (below[:, c] if side else ~below[:, c]),
               lambda k, c=c: f"{law.names[c]} deflection {x[k, c]:.6g} {length} is outside the "
               f"tested range [{model.tested_lo[c]:.6g}, {model.tested_hi[c]:.6g}] {length} of its constants",
               lambda k, c=c: ("untested", law.names[c], x[k, c],
                               _nearer(x[k, c], model.tested_lo[c], model.tested_hi[c]), length))
              for c in range(untested.shape[1]) for side in (True, False)]
    kinds.append((f8 < 0.0, lambda k: f"facet force F8 = {f8[k]:.6g} {force} < 0: the bilateral facet carries "
                  "tension (the facets would separate)", lambda k: ("facet_tension", "F8", f8[k], 0.0, force)))
    if model.joint.trig == "small_angle":
        kinds.append((np.abs(gamma_deg) > SMALL_ANGLE_LIMIT_DEG, lambda k: f"rotation {gamma_deg[k]:.4g} deg "
                      f"exceeds the small-angle limit {SMALL_ANGLE_LIMIT_DEG} deg",
                      lambda k: ("small_angle", "gamma", gamma_deg[k],
                                 math.copysign(SMALL_ANGLE_LIMIT_DEG, gamma_deg[k]), "deg")))
    found = [(int(np.argmax(hit)), int(hit.sum()), text, numbers) for hit, text, numbers in kinds if hit.any()]
    out = []
    for k, count, text, numbers in sorted(found, key=lambda f: f[0]):
        kind, subject, value, limit, unit = numbers(k)
        out.append(RangeNote(f"{prefix}t = {t[k]:.6g} s: {text(k)} (at {count} of {n} steps)", kind=kind,
                             subject=f"{prefix.removesuffix(': ')}.{subject}" if prefix else subject,
                             time=t[k], value=value, limit=limit, unit=unit, count=count, steps=n))
    return out


def range_warnings(history: History, every: int = 1) -> list[str]:
    """First departure of each kind from the range of the model (:func:`level_range_warnings`) and from
    the velocity term's stability (MODEL.md §9); one line each.

    ``every``: judge only every ``every``-th step (the rows of a load table the history subdivided).
    """
    model = history.model
    law = model.law
    lay = model.layout
    rows = range(0, sum(st.record.converged for st in history.steps), every)
    done = [history.steps[k] for k in rows]
    if not done:  # not even the first step converged: no state to judge (the failure says why)
        return []
    t = np.asarray(history.loads.t, dtype=float)[list(rows)]
    x = np.array([np.asarray(st.law["x"]) for st in done]).reshape(len(done), -1)
    out = level_range_warnings(model, t, x, np.array([st.z[lay.F8] for st in done]),
                               np.array([st.z[lay.GAMMA] for st in done]))
    length, force = _unit_names(model)
    seen: set = set()
    for i, (k, st) in enumerate(zip(rows, done, strict=True)):
        at = f"t = {t[i]:.6g} s"
        hz = st.hazard
        if hz.damping_min_eig < 0.0 and "damping" not in seen:
            seen.add("damping")
            worst = int(np.argmin(st.law["dP_dv"]))
            to_si = _DAMPING_TO_SI.get(model.joint.units)
            damping, scale = ("N s/m", to_si) if to_si is not None else (f"{force} s/{length}", 1.0)
            out.append(RangeNote(
                f"{at}: damping matrix indefinite (smallest eigenvalue {scale * hz.damping_min_eig:.4g} "
                f"{damping}); {law.names[worst]} has damping coefficient {scale * st.law['dP_dv'][worst]:.4g} "
                f"{damping} at deflection {x[i, worst]:.4g} {length} (velocity form {model.joint.law_form}, "
                "MODEL.md §9)", kind="damping", subject="damping matrix", time=t[i],
                value=scale * hz.damping_min_eig, limit=0.0, unit=damping))
        if hz.growth_rate > 0.0 and "growth" not in seen:
            seen.add("growth")
            dt_note = ""
            if len(history.loads) > 1:
                j = max(k, 1)
                dt = float(history.loads.t[j] - history.loads.t[j - 1])
                dt_note = (f"; s·dt = {hz.growth_rate * dt:.3g} with dt = {dt:.3g} s, backward-Euler factor "
                           f"1/(1 - s·dt) = {1.0 / (1.0 - hz.growth_rate * dt):.3g} per step: the history is not a "
                           "converged solution")
            out.append(RangeNote(f"{at}: the quasi-static rate problem has a growing mode, rate "
                                 f"{hz.growth_rate:.4g} /s (time constant {1.0 / hz.growth_rate:.3g} s){dt_note}",
                                 kind="growth", subject="rate problem", time=t[i], value=hz.growth_rate, limit=0.0,
                                 unit="1/s"))
    return out


def result_columns(history: History) -> dict[str, np.ndarray]:
    """Assemble the result table (MODEL.md §11) from the computed steps."""
    model, loads = history.model, history.loads
    lay, n = model.layout, model.n
    steps = history.steps
    K = len(steps)
    Z = np.array([s.z for s in steps]).reshape(K, lay.size)
    X = np.array([np.asarray(s.law["x"]) for s in steps]).reshape(K, -1)
    P = np.array([np.asarray(s.law["P"]) for s in steps]).reshape(K, -1)
    cols: dict[str, np.ndarray] = {
        "t": loads.t[:K], "F13": loads.F13[:K], "F23": loads.F23[:K], "M3": loads.M3[:K],
        "x23": Z[:, lay.X23], "y23": Z[:, lay.Y23], "x32": Z[:, lay.X32], "y32": Z[:, lay.Y32],
        "gamma": Z[:, lay.GAMMA], "gamma_deg": np.degrees(Z[:, lay.GAMMA]), "F8": Z[:, lay.F8],
        "F12": Z[:, lay.F12], "F22": Z[:, lay.F22], "M2": Z[:, lay.M2],
    }
    points = np.full((K, 4), np.nan)  # O3 and C; NaN for a failed step off a facet curve
    for k, z in enumerate(Z):
        if steps[k].open:  # facets apart: O3 from C7's first element point, no contact point
            r2 = z[lay.dx][0] + model.P1[0, 0] + model.I[0, 0], z[lay.dy][0] + model.P1[0, 1] + model.I[0, 1]
            M = frame_matrix(model.alpha, z[lay.GAMMA], model.joint.trig)
            points[k, :2] = np.asarray(r2) - M @ model.P2[0]
            continue
        try:
            geo = model.geometry(z[lay.X23], z[lay.X32], z[lay.GAMMA])
        except FacetRangeError:
            continue
        points[k] = (*geo.O3, *geo.C)
    cols["O3_x"], cols["O3_y"], cols["C_x"], cols["C_y"] = points.T
    fx, fy = Z[:, lay.fx], Z[:, lay.fy]
    dx, dy = Z[:, lay.dx], Z[:, lay.dy]
    for i, eid in enumerate(model.ids):
        cols[f"d{eid}_x"], cols[f"d{eid}_y"] = dx[:, i], dy[:, i]
        where = np.flatnonzero(model.channels.element == i)  # its channels: x, y (component) or one (axial)
        if len(where) == 2:
            cols[f"del{eid}_x"], cols[f"del{eid}_y"] = X[:, where[0]], X[:, where[1]]
            cols[f"P{eid}_x"], cols[f"P{eid}_y"] = P[:, where[0]], P[:, where[1]]
        else:
            cols[f"L{eid}"] = np.hypot(model.I[i, 0] + dx[:, i], model.I[i, 1] + dy[:, i])
            cols[f"del{eid}"], cols[f"P{eid}"] = X[:, where[0]], P[:, where[0]]
        cols[f"f{eid}_x"], cols[f"f{eid}_y"] = fx[:, i], fy[:, i]
        cols[f"f{eid}_mag"] = np.hypot(fx[:, i], fy[:, i])
    cols["f8_x"], cols["f8_y"] = fx[:, n], fy[:, n]
    flags = [channel_flags(model, x) for x in X]
    cols["n_branch_viol"] = np.array([f[0].sum() for f in flags], dtype=float)
    cols["n_tested_viol"] = np.array([f[1].sum() for f in flags], dtype=float)
    cols["facet_tension"] = (Z[:, lay.F8] < 0.0).astype(float)
    if model.joint.facet_contact == "unilateral":
        cols["facet_open"] = np.array([float(s.open) for s in steps])
    cols["iterations"] = np.array([s.record.iterations for s in steps], dtype=float)
    cols["residual_inf"] = np.array([s.record.residual_inf[-1] if s.record.residual_inf else np.nan
                                     for s in steps])
    cols["converged"] = np.array([float(s.record.converged) for s in steps])
    cols["wall_s"] = np.array([s.wall_s for s in steps])
    cols["damping_min_eig"] = np.array([s.hazard.damping_min_eig for s in steps])
    cols["growth_rate"] = np.array([s.hazard.growth_rate for s in steps])
    cols["amplification"] = np.array([s.hazard.amplification for s in steps])
    cols["stable"] = np.array([float(s.hazard.stable) for s in steps])
    return cols
