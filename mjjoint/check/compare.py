"""Engine against reference on one exported joint (or chain) and history: DESIGN.md §5's table.

:func:`compare` runs the engine (quasi-static or dynamic) on a scene, exports the
joint the engine simulated (:func:`mjjoint.scene.export.export_joint`), solves it with the
independent reference (``mjjoint_reference``) on the same loads, and returns the
deviation of γ, x23, x32, F8 and every element force with the bound that applies. On a
chain scene (:func:`mjjoint.scene.params.chain_levels`) it exports the chain
(:func:`mjjoint.scene.export.export_chain`), solves it with the reference's chain solver and
compares those quantities per level and every vertebra's pose.

Relative deviation (DESIGN.md §5): ``max_t |q_e − q_r|`` over the range of ``q_r``;
where the range is below 1e-3 of ``max |q_r|``, over ``max |q_r|``; where both are
zero, the absolute deviation.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mjjoint.check.floors import range_floor
from mjjoint.check.notes import warning_objects
from mjjoint.engine.dynamic import DEFAULT_INTEGRATOR, DEFAULT_TIMESTEP, run_dynamic
from mjjoint.engine.load_table import load_scene
from mjjoint.engine.quasistatic import damping_hazard, solve_history
from mjjoint.engine.scene import Scene
from mjjoint.errors import ConvergenceError, InputError
from mjjoint.model.geometry import Circle
from mjjoint.model.joint import Joint
from mjjoint.scene.configure import Options
from mjjoint.scene.facets import FACET_CONTACT

__all__ = ["AGAINST", "BOUNDS", "EVENT_WINDOW_S", "Comparison", "compare", "deviation"]

BOUNDS = {"quasistatic_circle": 1e-6, "quasistatic_polynomial_equality": 1e-4, "quasistatic_polynomial_contact": 1e-4,
          "dynamic_circle": 1e-4,
          "dynamic_polynomial_equality": 1e-3, "dynamic_polynomial_contact": 1e-3, "dynamic_against_quasistatic": 1e-2,
          "dynamic_unilateral": 1e-3, "dynamic_unilateral_away": 1e-4}
"""DESIGN.md §5's bounds on the relative deviation. ``dynamic_*``: the engine's dynamic run against the dynamic
reference (:func:`mjjoint_reference.dynamic.dynamic.solve_dynamic`, C7's mass and inertia); the polynomial scenes'
follower (regularisation masses of 0.5 % of C7's, plus armature) is carried by the reference too
(:func:`follower_inertia`, docs/MODEL.md §17.2), and what is left is MuJoCo's soft facet constraint, converging in dt.
``dynamic_against_quasistatic``: against the massless reference, which C7's inertia departs from by ringing.
``quasistatic_polynomial_contact``: polynomial facets in contact mode (the follower's gap slide h limited,
:mod:`mjjoint.scene.facets`) against the reference's solve (unilateral where the joint's facets open).
``dynamic_polynomial_contact``: a single joint's or a chain's dynamic run in contact mode on polynomial facets (the
facets switched between steps, :mod:`mjjoint.engine.facet_switch`) against the unilateral dynamic reference with the
same follower, its gap slide's armature included; on circular facets in contact mode ``dynamic_circle`` applies.
``dynamic_unilateral``: an impact run with facets that open (``--facet contact``) against the unilateral reference, over
the run; ``dynamic_unilateral_away``: the same at the rows farther than :data:`EVENT_WINDOW_S` from every opening and
closing of the reference (MuJoCo's soft contact lets go and takes hold over a few of its time constants, 2·dt, and the
rows there are not converged in dt: docs/VALIDATION.md §7)."""

EVENT_WINDOW_S = 1e-3
"""Half width [s] of the window about each facet opening or closing that ``dynamic_unilateral_away`` leaves out."""

AGAINST = ("dynamic", "quasistatic")
"""What a dynamic run is judged against: the dynamic reference, or the massless quasi-static one."""

#: A dynamic run integrates the continuous input (the load rows interpolated linearly in time).
#: The reference's backward-difference velocity errs at first order in its step (on the default
#: ramp at 2 ms: 0.5 % of F8's range against the converged history), so for a dynamic comparison
#: the reference solves the same piecewise-linear input on each load interval subdivided this
#: many times and is compared at the load rows.
DYNAMIC_REFERENCE_REFINEMENT = 16


@dataclass
class Comparison:
    """The table of DESIGN.md §5 for one run."""

    settings: dict[str, Any]
    quantities: dict[str, dict[str, float | bool | None]]
    engine: dict[str, np.ndarray] = field(repr=False)
    reference: dict[str, np.ndarray] = field(repr=False)
    warnings: list[str] = field(default_factory=list)
    """Where the solution leaves the range of the model (the reference's range checks,
    :func:`mjjoint_reference.quasistatic.history.range_warnings`): one line per kind and channel."""
    engine_scene: Scene | None = field(default=None, repr=False)
    """The engine's scene as its run left it: its model and data, so its tissue slots (the damage states,
    MODEL.md §18.1) at the last row."""
    reference_history: Any = field(default=None, repr=False)
    """The reference's history as its solver returned it (its steps, and its model's law state at the end)."""

    @property
    def passed(self) -> bool:
        """Every bound that applies holds, over the whole history (an unstable run, or a reference that stopped,
        fails)."""
        return (not self.settings.get("unstable") and not self.settings.get("reference_failure")
                and all(q["pass"] is not False for q in self.quantities.values()))

    def as_json(self) -> dict[str, Any]:
        """``{"pass", "settings", "quantities", "warnings"}`` as ``mjjoint compare --json`` prints it."""
        return {"pass": self.passed, "settings": self.settings, "quantities": self.quantities,
                "warnings": warning_objects(self.warnings)}


def deviation(engine: np.ndarray, reference: np.ndarray, floor: float = 0.0) -> tuple[float, float]:
    """``(max_abs, max_rel)`` of DESIGN.md §5, the normaliser never below ``floor``
    (:mod:`mjjoint.check.floors`; 0: none)."""
    e, r = np.asarray(engine, float), np.asarray(reference, float)
    n = min(len(e), len(r))
    e, r = e[:n], r[:n]
    max_abs = float(np.max(np.abs(e - r))) if n else float("nan")
    peak = float(np.max(np.abs(r))) if n else 0.0
    span = float(r.max() - r.min()) if n else 0.0
    if span >= 1e-3 * peak and span > floor:
        return max_abs, max_abs / span
    if peak > floor:
        return max_abs, max_abs / peak
    return max_abs, max_abs / floor if floor > 0 else max_abs


def subdivide(loads: np.ndarray, parts: int) -> np.ndarray:
    """The load table with every interval split into ``parts`` equal steps (linear interpolation).

    Rows ``k·parts`` of the result are the original rows.
    """
    t = loads[:, 0]
    fine = np.concatenate([np.linspace(t[k], t[k + 1], parts, endpoint=False) for k in range(len(t) - 1)]
                          + [t[-1:]])
    return np.column_stack([fine] + [np.interp(fine, t, loads[:, c]) for c in range(1, loads.shape[1])])


def _bound(scene: Scene, mode: str, against: str) -> float | None:
    """DESIGN.md §5's bound for this comparison (:data:`BOUNDS`)."""
    circles = all(isinstance(lv.joint.t1_facet, Circle) and isinstance(lv.joint.c7_facet, Circle)
                  for lv in scene.levels)
    if mode == "dynamic" and against == "quasistatic":
        return BOUNDS["dynamic_against_quasistatic"]
    kind = "dynamic" if mode == "dynamic" else "quasistatic"
    return BOUNDS[f"{kind}_circle"] if circles else BOUNDS[f"{kind}_polynomial_{scene.facet}"]


def compare(scene_path: str, loads: np.ndarray, *, mode: str = "quasistatic", facet: str = "equality",
            options: Options | None = None, timestep: float = DEFAULT_TIMESTEP,
            integrator: str = DEFAULT_INTEGRATOR, against: str | None = None, progress=None,
            reference_progress=None) -> Comparison:
    """Run engine and reference on the same model and history.

    Parameters
    ----------
    scene_path : str
        MJCF scene.
    loads : ndarray, shape (m, 1 + 3 n)
        ``t, F13, F23, M3`` in SI (the scene's units); for a chain scene of n levels a
        triple per moving vertebra, bottom-up (:func:`mjjoint.model.loads.read_chain_loads`).
    mode : {"quasistatic", "dynamic"}
    facet : {"equality", "contact"}
    options : Options, optional
        Physics options; default the scene's.
    timestep : float
        Dynamic runs only: MuJoCo's time step.
    integrator : {"RK4", "Euler", "implicitfast"}
        Dynamic runs only: MuJoCo's integrator (:data:`mjjoint.engine.dynamic.INTEGRATORS`).
    against : {"dynamic", "quasistatic"}, optional
        Dynamic runs only: judge the run against the dynamic reference (every moving body's mass and
        inertia, the default) or the massless quasi-static reference (solved on each load interval
        subdivided :data:`DYNAMIC_REFERENCE_REFINEMENT` times).
    progress : callable, optional
        Called with the number of engine load steps finished.
    reference_progress : callable, optional
        Called with the number of reference steps finished: the load rows the dynamic reference has reached,
        or the quasi-static reference's steps (of ``(len(loads) - 1) · refinement + 1``).

    Returns
    -------
    Comparison
        Quantities ``gamma``, ``x23``, ``x32``, ``F8`` and ``f{j}_mag``, each with
        ``max_abs``, ``max_rel``, ``bound`` (``None``: printed, no bound) and ``pass``;
        for a chain the same per level (``L{k}.gamma`` …, level frame) and every moving
        vertebra's ``V{k}.x``, ``V{k}.y``, ``V{k}.theta``, against the reference's chain
        solver (docs/CHAIN.md).

    Raises
    ------
    mjjoint_reference.ConvergenceError
        If the reference's chain solver fails at a step.
    InputError
        For an unknown ``against``, or one given for a quasi-static run.
    """
    from mjjoint_reference import Loads, load_joint
    from mjjoint_reference import solve_history as reference_history
    from mjjoint_reference.quasistatic.history import range_warnings

    if mode not in ("quasistatic", "dynamic"):
        raise ValueError(f"mode must be 'quasistatic' or 'dynamic', got {mode!r}")
    loads = np.asarray(loads, dtype=float)
    if mode == "quasistatic":
        scene = Scene(scene_path, options=options, facet=facet, loads0=loads[0, 1:])
    else:  # with room for its load table
        scene = load_scene(scene_path, loads, options=options, facet=facet, loads0=loads[0, 1:])
    against = _against(mode, against)
    if mode == "quasistatic":
        run = solve_history(scene, loads, progress=progress)
        dt = float(loads[1, 0] - loads[0, 0]) if len(loads) > 1 else None
        extra: dict[str, Any] = {"hazard": run.hazard.message(dt) if run.hazard else None}
    else:
        scene.reset()
        hazard = damping_hazard(scene)
        dyn = run_dynamic(scene, loads, timestep=timestep, integrator=integrator, progress=progress)
        run = dyn
        extra = {"against": against, "timestep": dyn.timestep, "integrator": dyn.integrator,
                 "unstable": dyn.unstable,
                 "instability": dyn.instability,
                 "mass": _moving_mass(scene), "start": dyn.start,
                 "start_residual": dyn.start_residual,
                 "hazard": hazard.message(None) if hazard.hazardous else None}
    exported = scene.exported()
    refine = DYNAMIC_REFERENCE_REFINEMENT if against == "quasistatic" and mode == "dynamic" else 1
    fine = subdivide(loads, refine)
    _check_engine_converged(run.columns)
    events: list[dict[str, Any]] = []
    if against == "dynamic":
        history, notes = _dynamic_reference(exported, loads, reference_progress, follower_inertia(scene),
                                            "unilateral" if scene.facet == "contact" else "bilateral")
        ref, failure = history.columns, None if history.failure is None else str(history.failure)
        events = [e.as_dict() for e in history.events]
        extra["reference"] = "dynamic (scipy Radau, rtol 1e-10)"
        if failure is not None:
            extra["reference_failure"] = failure
        names = _quantities(scene.joint) if scene.chain is None else _chain_quantities(scene)
        if scene.chain is not None:
            extra["levels"] = list(scene.chain.level_names)
    elif scene.chain is None:
        if scene.facet == "contact" and not scene.options.velocity_enabled:  # one-sided facets: the active-set solve
            exported = {**exported, "facet_contact": FACET_CONTACT[scene.facet]}
        history = reference_history(load_joint(exported), Loads.from_arrays(*fine.T), solver="full",
                                    progress=reference_progress)
        if history.failure is not None:
            raise ConvergenceError(history.failure.step // refine, f"reference solver: {history.failure}")
        ref = history.columns
        notes = range_warnings(history, every=refine)
        names = _quantities(scene.joint)
    else:
        history, notes = _chain_reference(exported, fine, refine, reference_progress)
        ref = history.columns
        names = _chain_quantities(scene)
        extra["levels"] = list(scene.chain.level_names)
    rc = {name: values[::refine] for name, values in ref.items()}
    if refine > 1:
        extra["reference_substeps"] = refine
    bound = _bound(scene, mode, against)
    away = None
    if against == "dynamic" and scene.facet == "contact":
        extra["facet_events"] = events
        extra["engine_facet_events"] = [{"t": t, "level": k + 1, "kind": kind} for t, k, kind in dyn.facet_events]
        away = away_rows(run.columns["t"], [e["t"] for e in events])
        extra["event_window_s"] = EVENT_WINDOW_S
    quantities: dict[str, dict[str, float | bool | None]] = {}
    for name in names:
        floor = range_floor(name)
        max_abs, max_rel = deviation(run.columns[name], rc[name], floor)
        quantities[name] = {"max_abs": max_abs, "max_rel": max_rel, "bound": bound, "pass": bool(max_rel <= bound),
                            "range_floor": floor}
        if away is not None:  # measured away from the openings and closings (no bound of its own)
            quantities[name]["max_rel_away"] = _relative_away(run.columns[name], rc[name], floor, away)
    o = scene.options
    settings = {"scene": str(scene_path), "mode": mode, "facet": facet, "element_model": o.element_model,
                "velocity": o.velocity_enabled, "velocity_form": o.velocity_form, "slack": o.slack,
                "steps": len(loads)} | extra
    return Comparison(settings, quantities, run.columns, rc, notes, scene, history)


def _against(mode: str, against: str | None) -> str | None:
    """The reference a run is judged against (None for a quasi-static run)."""
    if mode != "dynamic":
        if against is not None:
            raise InputError("against", "to be given only for a dynamic run", against)
        return None
    if against is None:
        return "dynamic"
    if against not in AGAINST:
        raise InputError("against", f"one of {AGAINST}", against)
    return against


def _chain_quantities(scene: Scene) -> list[str]:
    """The compared columns of a chain: every level's, and every moving vertebra's pose."""
    names = [f"L{k}.{q}" for k, lv in enumerate(scene.levels, start=1) for q in _quantities(lv.joint)]
    return names + [f"V{k}.{q}" for k in range(1, len(scene.levels) + 1) for q in ("x", "y", "theta")]


def follower_inertia(scene: Scene) -> list[dict[str, float]] | None:
    """Per level, what the facet follower of a scene moves besides the level's superior vertebra (polynomial facets;
    :mod:`mjjoint.scene.facets`), in the scene's SI units: its body's mass and sagittal moment of inertia (welded to
    the vertebra at its mass centre) and the armatures of its slides, hinges and gap slide h (it moves only where the
    facets open, in contact mode), as :class:`mjjoint_reference.dynamic.dynamic.FollowerInertia` takes them
    (docs/MODEL.md §17.2). None without followers (circular facets)."""
    if not all(level.follower for level in scene.levels):
        return None
    m, out = scene.model, []
    for level in scene.levels:
        joints = level.follower  # x23, y23, t1, h, c7, x32, y32 (FOLLOWER_JOINTS)
        body = m.body(f"{level.superior}_follower").id
        armature = [float(m.dof_armature[m.jnt_dofadr[j]]) for j in joints]
        out.append({"mass": float(m.body_mass[body]), "inertia": float(m.body_inertia[body][1]),
                    "slide_armature": armature[0], "hinge_armature": armature[2], "gap_armature": armature[3]})
    return out


def away_rows(t: np.ndarray, instants: list[float], window: float = EVENT_WINDOW_S) -> np.ndarray:
    """The rows at times ``t`` farther than ``window`` [s] from every instant (a facet's openings and closings)."""
    t = np.asarray(t, dtype=float)
    if not instants:
        return np.ones(len(t), dtype=bool)
    return np.min(np.abs(t[:, None] - np.asarray(instants, dtype=float)[None, :]), axis=1) > window


def _relative_away(engine: np.ndarray, reference: np.ndarray, floor: float, away: np.ndarray) -> float | None:
    """The largest deviation at the ``away`` rows, over the normaliser of the whole run (:func:`deviation`); None
    where no row is away."""
    n = min(len(engine), len(reference), len(away))
    rows = np.flatnonzero(away[:n])
    if not rows.size:
        return None
    max_abs, max_rel = deviation(engine[:n], reference[:n], floor)
    away_abs = float(np.max(np.abs(np.asarray(engine, float)[rows] - np.asarray(reference, float)[rows])))
    return away_abs * (max_rel / max_abs) if max_abs > 0 else 0.0


def _dynamic_reference(exported: dict[str, Any], loads: np.ndarray, progress=None,
                       followers: list[dict[str, float]] | None = None, facets: str = "bilateral"
                       ) -> tuple[Any, list[str]]:
    """The dynamic reference's history of the exported joint or chain (each moving body with its ``inertial``)
    under ``loads`` (its columns, why it stopped, its facet events: ``facets`` "unilateral", every opening and
    closing, :meth:`mjjoint_reference.dynamic.facet_events.FacetEvent.as_dict`) and its range (and, for a joint,
    hazard) warnings. ``followers`` (:func:`follower_inertia`, the exported description's SI units): the reference
    carries the engine's followers as a part of the model."""
    from mjjoint_reference import Loads, load_joint
    from mjjoint_reference.chain.chain_description import parse_chain
    from mjjoint_reference.chain.chain_dynamic import solve_chain_dynamic
    from mjjoint_reference.chain.chain_loads import ChainLoads
    from mjjoint_reference.dynamic.dynamic import FollowerInertia, solve_dynamic

    if exported["schema"] == "eddy-chain/1":
        chain = parse_chain(exported)
        inertias = None if followers is None else [FollowerInertia(**f) for f in followers]
        history = solve_chain_dynamic(chain, ChainLoads(loads[:, 0], loads[:, 1:].reshape(len(loads), -1, 3)),
                                      progress=progress, followers=inertias, facets=facets)
        notes = history.range_warnings()
    else:
        history = solve_dynamic(load_joint(exported), Loads.from_arrays(*loads.T), progress=progress,
                                follower=None if followers is None else FollowerInertia(**followers[0]),
                                facets=facets)
        notes = history.warnings
    return history, notes


def _moving_mass(scene: Scene) -> float | dict[str, float]:
    """C7's mass [kg]; for a chain, every moving vertebra's (bottom-up)."""
    masses = {lv.superior: float(scene.model.body_mass[lv.body]) for lv in scene.levels}
    return next(iter(masses.values())) if scene.chain is None else masses


def _quantities(joint: Joint) -> list[str]:
    """The compared columns of one joint level."""
    return ["gamma", "x23", "x32", "F8"] + [f"f{e.id}_mag" for e in joint.elements]


def _check_engine_converged(columns: dict[str, np.ndarray]) -> None:
    """Raise if a quasi-static engine step did not converge (never compare a partial history)."""
    if "converged" in columns and not np.all(columns["converged"] == 1.0):
        k = int(np.flatnonzero(columns["converged"] != 1.0)[0])
        raise ConvergenceError(k, f"engine: load step {k} (t = {columns['t'][k]:.6g}) did not converge "
                                  f"(scaled residual {columns['residual_inf'][k]:.3e} after "
                                  f"{int(columns['iterations'][k])} Newton iterations, the retries of docs/MODEL.md §9 "
                                  f"included)")


def _chain_reference(exported: dict[str, Any], loads: np.ndarray, every: int,
                     progress=None) -> tuple[Any, list[str]]:
    """The reference's chain history of ``exported`` under ``loads`` (its columns: docs/CHAIN.md §5) and
    its range warnings at every ``every``-th step (the table's rows)."""
    from mjjoint_reference.chain.chain_description import parse_chain
    from mjjoint_reference.chain.chain_history import solve_chain_history
    from mjjoint_reference.chain.chain_loads import ChainLoads

    chain = parse_chain(exported)
    history = solve_chain_history(chain, ChainLoads(loads[:, 0], loads[:, 1:].reshape(len(loads), -1, 3)),
                                  progress=progress)
    if history.failure is not None:
        raise history.failure
    return history, history.range_warnings(every)
