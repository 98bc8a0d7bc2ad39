"""The segment test of one level: a single joint, or one level of a chain cut out as the chain builds it.

A level of a chain description (``eddy-chain/1``, docs/CHAIN.md) is the joint the chain builds for it: its own
keys (geometry, elements, facets, initial state) with the chain's physics options and units
(:func:`level_joint`, the same merge as :func:`mjjoint.scene.chain.parse_chain` and the reference's
``chain_description``), with its two vertebrae and nothing else. It is run through the segment protocol of
:mod:`mjjoint.validation.segment` (pure moment under an axial preload, quasi-static, velocity term off) by the
reference and, on a scene of the cut-out level, by the engine.

Each point (level, direction, moment) gets a **role** against the shipped segment data
(``mjjoint/data/validation/nightingale_segment/``): ``fitted`` where the level's calibration names that data set
(``calibration.fitted_on``: ``nightingale_<level>_<direction>``, e.g. ``nightingale_c4c5_flexion``), then no proof;
``prediction`` where at least :data:`MIN_SPECIMENS` specimens of that level and direction reach the moment;
``no data`` otherwise. A judged point (fitted or prediction) carries the specimens' range, mean, SD and its z-score.
A chain **scene** does not carry its levels' calibration records (the chain builder writes none): its points with
data get the role ``unknown`` (judged, but whether fitted or predicted needs the description JSON).
"""

from __future__ import annotations

import copy
import math
import tempfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mjjoint import units as unit_conversion
from mjjoint.errors import InputError
from mjjoint.validation.corridor import corridor
from mjjoint.validation.data import DIRECTIONS, SegmentCurve
from mjjoint.validation.segment import MOMENT_STEP_NM, PRELOAD_N, moment_grid, run_engine, run_reference

DEFAULT_MOMENTS = (1.0, 1.5, 2.0, 3.5)
STEP_NM = MOMENT_STEP_NM
"""Moment step of the levels' runs (the reported moments are steps): the protocol's (docs/VALIDATION.md §3). Where
the engine's quasi-static Newton stalls at an element's slack or ramp kink, the step is solved again with the other
side's Jacobian (docs/MODEL.md §9): a soft level that shears by half a millimetre in one step (C3-C4 in extension
from 0.125 to 0.25 N·m; C2-C3 stalled at the same step) converges as every other; a run that still does not is
reported, not compared."""
MIN_SPECIMENS = 3
SINGLE_JOINT_LEVEL = "C7-T1"
"""The level a single joint stands for (Eddy's joint is C7–T1)."""
ROLES = ("fitted", "prediction", "unknown", "no data")
VALIDATE_MOMENTS = (1.5, 2.0, 3.5)
"""The moments ``mjjoint validate`` judges a chain's levels at."""


def data_level(name: str) -> str:
    """The data's spelling of a level (``C4-C5`` → ``C4C5``)."""
    return name.replace("-", "")


def data_set(level: str, direction: str) -> str:
    """The name a calibration uses for one level's and direction's segment data (``nightingale_c4c5_flexion``)."""
    return f"nightingale_{data_level(level).lower()}_{direction}"


@dataclass(frozen=True)
class Subject:
    """One joint to test: a single joint, or one level of a chain.

    Attributes
    ----------
    level : str
        Its level name (``C4-C5``).
    joint : dict
        The joint description (MODEL.md §11), in the description's units.
    scene : str or None
        A scene of exactly this joint, if the input was one.
    fitted_on : tuple of str or None
        The data sets its calibration names; None where the input cannot say (a level of a chain scene).
    """

    level: str
    joint: dict[str, Any]
    scene: str | None
    fitted_on: tuple[str, ...] | None


def _fitted_on(obj: Mapping[str, Any]) -> tuple[str, ...]:
    cal = obj.get("calibration", {})
    return tuple(cal.get("fitted_on", [])) if isinstance(cal, dict) else ()


def level_joint(chain_obj: Mapping[str, Any], k: int) -> dict[str, Any]:
    """Level ``k`` of a chain description as the joint the chain builds for it (module docstring), a copy."""
    from mjjoint_reference.chain.chain_description import JOINT_SCHEMA, LEVEL_KEYS, PHYSICS_KEYS

    physics = {key: chain_obj[key] for key in PHYSICS_KEYS if key in chain_obj}
    level = chain_obj["levels"][k]
    return copy.deepcopy({**physics, **{key: v for key, v in level.items() if key not in LEVEL_KEYS},
                          "schema": JOINT_SCHEMA, "units": chain_obj["units"]})


def subjects(path: Path, levels: Sequence[str] | None = None) -> tuple[str, list[Subject]]:
    """The model at ``path`` (joint JSON, single-joint scene or chain description) and its subjects.

    Parameters
    ----------
    levels : sequence of str, optional
        Level names to keep (default all). An unknown one is an :class:`InputError` naming ``--level``.

    Returns
    -------
    (kind, subjects) with kind ``"joint"`` or ``"chain"``.
    """
    from mjjoint_reference.formats.io import read_json

    if path.suffix.lower() == ".xml":
        from mjjoint.scene.export import export_chain, export_joint
        from mjjoint.scene.load import load_model
        from mjjoint.scene.params import chain_levels

        model = load_model(path)
        if chain_levels(model) is not None:
            obj, kind = export_chain(model), "chain"
        else:
            obj, kind = export_joint(model), "joint"
        scene = str(path) if kind == "joint" else None
    else:
        obj = read_json(str(path), "model")
        if not isinstance(obj, dict):
            raise InputError("(top level)", "a joint or chain description (a JSON object)", type(obj).__name__,
                             str(path))
        kind = "chain" if "levels" in obj else "joint"
        scene = None
    if kind == "joint":
        found = [Subject(SINGLE_JOINT_LEVEL, obj, scene, _fitted_on(obj))]
    else:
        chain = {k: v for k, v in obj.items() if k != "head"}
        names = [lv.get("name", f"{lv.get('superior')}-{lv.get('inferior')}") for lv in chain["levels"]]
        known = path.suffix.lower() != ".xml"  # a chain scene carries no calibration records
        found = [Subject(n, level_joint(chain, k), None, _fitted_on(chain["levels"][k]) if known else None)
                 for k, n in enumerate(names)]
    if levels:
        known = [s.level for s in found]
        for name in levels:
            if name not in known:
                raise InputError("--level", f"one of the model's levels {known}", name, str(path))
        found = [s for s in found if s.level in levels]
    return kind, found


@dataclass
class LevelResult:
    """The segment test of one subject: per direction the reference's and engine's runs, the points, and why the
    engine gave no comparison where it did not (``engine_failures``)."""

    subject: Subject
    runs: dict[str, Any] = field(default_factory=dict)
    engine: dict[str, Any] = field(default_factory=dict)
    points: list[dict[str, Any]] = field(default_factory=list)
    engine_failures: dict[str, str] = field(default_factory=dict)


def specimen_corridor(curves: Sequence[SegmentCurve], level: str, direction: str, moments: Sequence[float]):
    """The corridor of one level's and direction's specimens at ``moments`` (at least :data:`MIN_SPECIMENS`)."""
    sel = [(c.specimen, c.moment, c.rotation) for c in curves
           if c.level == data_level(level) and c.direction == direction]
    return corridor(sel, moments, MIN_SPECIMENS) if sel else None


def _num(v: float) -> float | None:
    return None if v is None or not math.isfinite(v) else float(v)


def points_of(subject: Subject, direction: str, run, engine, moments: Sequence[float],
              curves: Sequence[SegmentCurve]) -> list[dict[str, Any]]:
    """One point per moment: rotation, role, the specimens' corridor and the engine's deviation (module docstring).

    ``engine_vs_reference`` is |rotation(engine) − rotation(reference)| at that moment over the range of the
    reference's rotation in that direction. ``facet_tension``: the bilateral facet (eqs 2.2–2.4) pulls there
    (F8 < 0), so the rotation is the bilateral joint's, not that of facets free to separate.
    """
    c = specimen_corridor(curves, subject.level, direction, moments)
    fitted = subject.fitted_on is not None and data_set(subject.level, direction) in subject.fitted_on
    n_ref = run.rotation.size
    scale = float(np.ptp(run.rotation)) if n_ref else math.nan
    out = []
    for k, m in enumerate(moments):
        value = run.rotation_at(m)
        j = np.flatnonzero(np.isclose(run.moment, m, atol=1e-9))
        dev = math.nan
        if engine is not None and j.size and j[0] < min(n_ref, engine.rotation.size) and scale:
            dev = abs(float(engine.rotation[j[0]]) - value) / scale
        p: dict[str, Any] = {"level": subject.level, "direction": direction, "moment_Nm": float(m),
                             "rotation_deg": _num(value), "engine_vs_reference": _num(dev),
                             "facet_tension": bool(j.size and j[0] < n_ref and run.facet_force[j[0]] < 0.0)}
        defined = c is not None and bool(c.defined()[k])
        p["role"] = "no data" if not defined else (
            "unknown" if subject.fitted_on is None else ("fitted" if fitted else "prediction"))
        p["n"] = int(c.n[k]) if c is not None else 0
        if defined:
            low, high, mean, sd = (float(v[k]) for v in (c.low, c.high, c.mean, c.sd))
            p |= {"low": low, "high": high, "mean": mean, "sd": sd,
                  "z": _num((value - mean) / sd) if sd > 0 else None,
                  "inside": bool(math.isfinite(value) and low <= value <= high)}
        out.append(p)
    return out


def run_level(subject: Subject, moments: Sequence[float] = DEFAULT_MOMENTS, preload_n: float = PRELOAD_N,
              directions: Sequence[str] = DIRECTIONS, curves: Sequence[SegmentCurve] | None = None,
              engine: bool = True) -> LevelResult:
    """The segment test of ``subject`` (reference, then the engine on the same rows) and its points."""
    from mjjoint.errors import ConvergenceError
    from mjjoint.model.joint import parse_joint
    from mjjoint.scene.build import write_scene
    from mjjoint.scene.configure import Options
    from mjjoint.validation.data import load_segment_curves
    from mjjoint_reference import parse_joint as reference_joint

    curves = load_segment_curves() if curves is None else curves
    joint = reference_joint(subject.joint)
    options = Options.of(parse_joint(subject.joint))
    grid = moment_grid(tuple(moments), STEP_NM)
    result = LevelResult(subject)
    with tempfile.TemporaryDirectory() as tmp:
        for direction in directions:
            run = run_reference(joint, direction, preload_n=preload_n, moments=grid)
            result.runs[direction] = run
            agreement = None
            if engine and run.reached:
                where = subject.scene
                if where is None:
                    where = str(Path(tmp) / f"{direction}.xml")
                    row0 = unit_conversion.loads(run.loads[:1], run.units, unit_conversion.SI)[0, 1:]
                    write_scene(subject.joint, where, tuple(float(v) for v in row0))
                try:
                    agreement = run_engine(where, run, options)
                    result.engine[direction] = agreement
                except ConvergenceError as exc:  # no comparison of a partial history: say why
                    result.engine_failures[direction] = str(exc)
            result.points += points_of(subject, direction, run, agreement, moments, curves)
    return result


def summary(points: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Counts of the judged points: inside, and the predictions' mean |z|."""
    judged = [p for p in points if p["role"] != "no data"]
    pred = [p for p in judged if p["role"] == "prediction"]
    z = [abs(p["z"]) for p in pred if p.get("z") is not None]
    return {"points": len(points), "judged": len(judged), "inside": sum(bool(p.get("inside")) for p in judged),
            "not_computed": sum(p["rotation_deg"] is None for p in judged),
            "predictions": len(pred), "predictions_inside": sum(bool(p.get("inside")) for p in pred),
            "predictions_mean_abs_z": float(np.mean(z)) if z else None}


def chain_comparisons(results: Sequence[LevelResult]) -> tuple[list[dict[str, Any]], list[dict[str, Any]], list[str]]:
    """``mjjoint validate``'s comparisons of a chain: every judged point (fitted or prediction) of every level, and
    per level and direction the engine against the reference (cross-check); the points without data as informative
    entries; notes on what was not compared. Same fields as :func:`mjjoint.validation.report.comparison`."""
    from mjjoint.validation.report import relabel_steps, result_of

    comparisons, informative, notes = [], [], []
    for r in results:
        for p in r.points:
            value = p["rotation_deg"] if p["rotation_deg"] is not None else math.nan
            name = f"segment {p['level']} {p['direction']} at {p['moment_Nm']:g} N m"
            entry = {"name": name, "quantity": "rotation", "value": p["rotation_deg"], "low": p.get("low"),
                     "high": p.get("high"), "units": "deg", "role": p["role"], "mean": p.get("mean"),
                     "sd": p.get("sd"), "n": p["n"],
                     "ratio_to_mean": _num(value / p["mean"]) if p.get("mean") else None}
            if p["role"] == "no data":
                informative.append({**entry, "inside": False, "result": "no data"})
                continue
            result = result_of(value, p["low"], p["high"])
            comparisons.append({**entry, "inside": result == "inside", "result": result})
        for d, e in r.engine.items():
            q = max((p["engine_vs_reference"] for p in r.points
                     if p["direction"] == d and p["engine_vs_reference"] is not None), default=math.nan)
            bound = e.bound if e.bound is not None else math.nan
            result = result_of(e.max_rel_gamma, 0.0, bound)
            comparisons.append({"name": f"engine vs reference, segment {r.subject.level} {d}",
                                "quantity": "max relative deviation of gamma", "value": _num(e.max_rel_gamma),
                                "low": 0.0, "high": _num(bound), "units": "1", "inside": result == "inside",
                                "result": result, "role": "cross-check", "mean": None, "sd": None, "n": e.rows,
                                "ratio_to_mean": None, "rotation_deviation_of_range": _num(q)})
        for d, why in r.engine_failures.items():
            comparisons.append({"name": f"engine vs reference, segment {r.subject.level} {d}",
                                "quantity": "max relative deviation of gamma", "value": None, "low": 0.0,
                                "high": None, "units": "1", "inside": False, "result": "not_computed",
                                "role": "cross-check", "mean": None, "sd": None, "n": 0, "ratio_to_mean": None})
            notes.append(f"segment {r.subject.level} {d}: no engine comparison: {why}")
        for d, run in r.runs.items():
            if run.failure:
                notes.append(f"segment {r.subject.level} {d}: the reference stopped: {relabel_steps(run, run.failure)}")
    return comparisons, informative, notes


def level_element_comparisons(found: Sequence[Subject]) -> tuple[list[dict[str, Any]], list[str]]:
    """Each level's ligament laws against that level's Mattucci corridor (:func:`mjjoint.validation.elements.
    element_test` at the level), where it has the 3 specimens a corridor needs: role ``fitted`` when the level's
    calibration names the data (the laws were fitted on them), else ``prediction``."""
    from mjjoint.validation.data import load_ligament_curves
    from mjjoint.validation.elements import element_test
    from mjjoint.validation.failure_laws import curves_by_group
    from mjjoint.validation.report import comparison

    ligaments = load_ligament_curves()
    full = None  # the full curves (laws through failure), read where one is judged
    out, notes = [], []
    for s in found:
        slack = bool(s.joint.get("slack", False))
        for e in s.joint.get("elements", []):
            if e.get("kind") != "tension":
                continue
            if "law" in e:
                full = full if full is not None else curves_by_group()
                entries, note = _failure_law_comparisons(s, e["name"], full)
                out += entries
                notes += [note] if note else []
                continue
            test = element_test(e["name"], e["constants"], e["kind"], slack, s.joint["units"], ligaments, s.level)
            if test is None:
                notes.append(f"element {s.level} {e['name']}: fewer than 3 specimens of its data at this level: "
                             "not judged")
                continue
            fitted = s.fitted_on is not None and any(f"mattucci_{lig}" in s.fitted_on for lig in test.ligaments)
            role = "fitted" if fitted else ("unknown" if s.fitted_on is None else "prediction")
            for k, x in enumerate(test.corridor.at):
                out.append(comparison(f"element {s.level} {test.element} at {x * 1e3:.2f} mm", "force",
                                      float(test.model_force[k]), test.corridor, k, "N", role,
                                      bool(test.on_branch[k])))
    return out, notes


def _failure_law_comparisons(s: Subject, name: str, full: Mapping[str, Mapping[str, list]]
                             ) -> tuple[list[dict[str, Any]], str | None]:
    """The level's element ``name`` on its law through failure (MODEL.md §18) against the ARCGen corridor of that
    level's Mattucci full curves, failure included (:mod:`mjjoint.validation.arc_corridor`), every
    :data:`mjjoint.validation.failure_laws.CHECK_STEP` up to the law's failure deflection and at its failure point;
    role ``fitted`` when the level's calibration names the data (the laws were fitted on them, the level's own or
    pooled), else ``prediction``; or a note where the level has too few curves for a corridor. ``full``: the full
    curves by ligament and level (:func:`mjjoint.validation.failure_laws.curves_by_group`). The range of the curves
    at fixed deflections is not judged (:mod:`mjjoint.validation.arc_corridor` says why); where the law leaves it, a
    note says so."""
    from mjjoint.model.joint import parse_joint
    from mjjoint.validation.arc_corridor import ligament_corridor
    from mjjoint.validation.elements import ELEMENT_DATA, MIN_SPECIMENS, SIDES
    from mjjoint.validation.failure_laws import law_arc_corridor, law_corridor
    from mjjoint.validation.report import comparison

    data = ELEMENT_DATA.get(name, ())
    curves = full.get(data[0], {}).get(s.level, []) if len(data) == 1 else []
    arc = ligament_corridor(data[0], s.level) if len(curves) >= MIN_SPECIMENS else None
    if arc is None:
        return [], (f"element {s.level} {name} (law through failure): {len(curves)} full curve(s) of its data at this "
                    f"level, fewer than {MIN_SPECIMENS} for a corridor: not judged")
    law = next(e.law for e in parse_joint(s.joint).elements if e.name == name)
    fitted = s.fitted_on is not None and f"mattucci_{data[0]}" in s.fitted_on
    role = "fitted" if fitted else ("unknown" if s.fitted_on is None else "prediction")
    sides = SIDES.get(name, 1)
    c, force = law_arc_corridor(law, arc, sides)
    where = [f"at {x * 1e3:.2f} mm" for x in c.at[:-1]] + [f"at its failure point {c.at[-1] * 1e3:.2f} mm"]
    out = [comparison(f"element {s.level} {name} (law through failure, ARCGen corridor) {w}", "force",
                      float(force[k]), c, k, "N", role)
           for k, w in enumerate(where) if np.isfinite(c.low[k])]
    fixed, at_fixed = law_corridor(law, curves, MIN_SPECIMENS)
    left = [f"{x * 1e3:.2f} mm" for x, lo, hi, f in zip(fixed.at, fixed.low, fixed.high, at_fixed, strict=True)
            if np.isfinite(lo) and not lo <= f / sides <= hi]
    unreached = [f"{x * 1e3:.2f} mm" for x, lo in zip(c.at, c.low, strict=True) if not np.isfinite(lo)]
    said = ([f"outside the curves' range at fixed deflections at {', '.join(left)} (informative: the judged corridor "
             "is the ARCGen one, mjjoint.validation.arc_corridor)"] if left else []) + (
        [f"not judged at {', '.join(unreached)}, which its ARCGen corridor does not reach"] if unreached else [])
    return out, (f"element {s.level} {name} (law through failure): " + "; ".join(said)) if said else None


def validate_chain(path: Path) -> tuple[dict[str, Any], str, int]:
    """``mjjoint validate`` of a chain description: every level's segment test (:func:`run_level` at
    :data:`VALIDATE_MOMENTS`) judged against that level's specimens, and its ligament laws against that level's
    element corridors (:func:`level_element_comparisons`); returns the JSON summary, the table and the exit
    status (as :class:`mjjoint.validation.report.Report`'s: FAIL 1, INCOMPLETE 3, PASS 0)."""
    from collections import Counter

    from mjjoint.errors import ExitCode
    from mjjoint.validation.data import load_segment_curves
    from mjjoint.validation.report import RESULTS

    curves = load_segment_curves()
    _, found = subjects(path)
    results = [run_level(s, VALIDATE_MOMENTS, curves=curves) for s in found]
    comparisons, informative, notes = chain_comparisons(results)
    element_entries, element_notes = level_element_comparisons(found)
    comparisons += element_entries
    notes += element_notes
    n = Counter(c["result"] for c in comparisons)
    counts = {r: n.get(r, 0) for r in RESULTS}
    verdict = "FAIL" if counts["outside"] or counts["off_branch"] else (
        "INCOMPLETE" if counts["not_computed"] else "PASS")
    summary_ = {"pass": verdict == "PASS", "verdict": verdict, "counts": counts, "joint": path.name,
                "protocol": {"segment": (f"per level: the level cut out of the chain with its two vertebrae, "
                                         f"elements and facets; pure moments in {STEP_NM:g} N m steps under "
                                         f"{PRELOAD_N:g} N axial compression, reference and engine"),
                             "judged": (f"{list(VALIDATE_MOMENTS)} N m where at least {MIN_SPECIMENS} specimens of "
                                        "the level reach the moment (Nightingale, mjjoint/data/validation/"
                                        "nightingale_segment)"),
                             "elements": ("each level's ligaments where its data have at least "
                                          f"{MIN_SPECIMENS} specimens (Mattucci, mjjoint/data/validation/"
                                          "mattucci_ligaments): an Eq 2.1 law against the specimens' range at "
                                          "fixed deflections of the 'No Failure' curves, a law through failure "
                                          "against the ARCGen 1 SD corridor of the full curves (corridors/) up to "
                                          "and at its failure point")},
                "fitted_on": {r.subject.level: None if r.subject.fitted_on is None else list(r.subject.fitted_on)
                              for r in results},
                "comparisons": comparisons, "informative": informative, "notes": notes}

    def f(v, p=4):
        return f"{v:.{p}g}" if v is not None else "-"

    lines = [f"mjjoint validate: {path.name} (chain: {len(results)} levels)",
             f"{'comparison':<52} {'value':>10} {'low':>10} {'high':>10} {'mean':>9} {'ratio':>7}  {'role':<11} result"]
    for c in [*comparisons, *informative]:
        lines.append(f"{c['name']:<52} {f(c['value']):>10} {f(c['low']):>10} {f(c['high']):>10} {f(c['mean']):>9} "
                     f"{f(c['ratio_to_mean'], 3):>7}  {c['role']:<11} {c['result']}")
    lines.append(f"{counts['inside']} of {len(comparisons)} inside, {counts['outside']} outside, "
                 f"{counts['not_computed']} not computed: {verdict}")
    lines += [f"note: {t}" for t in notes]
    code = {"FAIL": ExitCode.MISMATCH, "INCOMPLETE": ExitCode.NO_CONVERGENCE, "PASS": ExitCode.OK}[verdict]
    return summary_, "\n".join(lines), int(code)
