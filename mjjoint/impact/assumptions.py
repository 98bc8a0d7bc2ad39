"""The assumptions an impact summary states, derived from the scene it ran (each scene states its own).

What is read from the scene: its levels (names), each element's Eq 2.1 constants A1..A4 matched against the
shipped constant sets — the paper's (Tables 4.1–4.2, :func:`mjjoint.law.constants.paper_constants`), the
physiological C7–T1 joint (``mjjoint/data/c7t1_physiological.json``) and the physiological neck's per-level fits
(``mjjoint/data/neck/anatomy/ligaments.json``, which says on which level's specimens each was fitted) —, each law
through failure matched against the fitted laws (``mjjoint/data/validation/mattucci_ligaments/failure_laws.json``),
the elements' tested ranges, the facets' curves, the slack rule, the element model, the velocity term, the
calibration data the scene names (``mjjoint_fitted_on``), the head and the C0–C2 hinge (against the shipped
``head.json``). What belongs to the run, not the scene (no muscles, T1's drive), is stated for every scene;
whether the dynamic reference ran is added by ``mjjoint impact``.
"""

from __future__ import annotations

import json
import math
from functools import cache

import mujoco
import numpy as np

from mjjoint import units as _units
from mjjoint.engine.scene import Scene
from mjjoint.law.constants import paper_constants
from mjjoint.law.failure import FIELDS as FAILURE_FIELDS
from mjjoint.law.failure import LAWS_FILE
from mjjoint.model.geometry import Circle
from mjjoint.resources import data_path
from mjjoint.scene.head_neck import TWO_JOINT_HEAD, Head, parse_head, read_head
from mjjoint.scene.muscles import read_muscles
from mjjoint.scene.params import FITTED_ON, FITTED_ON_SEPARATOR

__all__ = ["scene_assumptions"]

_RTOL = 1e-6
_SHORT = {"anterior_longitudinal_ligament": "A.L.L.", "posterior_longitudinal_ligament": "P.L.L.",
          "posterior_arch_ligaments": "posterior arch", "capsular_ligaments": "capsules", "disc_anterior": "disc",
          "disc_posterior": "disc"}


def _same(a, b, n: int = 4) -> bool:
    """The first ``n`` numbers of ``a`` and ``b`` equal to :data:`_RTOL` (Eq 2.1's A1..A4 by default)."""
    return bool(np.allclose(np.asarray(a, dtype=float)[:n], np.asarray(b, dtype=float)[:n], rtol=_RTOL, atol=0.0))


@cache
def _known_sets() -> tuple[dict, dict, dict]:
    """The paper's constants (SI) per element name, the physiological joint's, the per-level fits' entries."""
    p = paper_constants(units=_units.SI)
    paper = {"disc_anterior": p.disc, "disc_posterior": p.disc, "anterior_longitudinal_ligament": p.ALL,
             "posterior_longitudinal_ligament": p.PLL, "posterior_arch_ligaments": p.arch}
    physio = {e["name"]: e["constants"]
              for e in json.loads(data_path("c7t1_physiological.json").read_text(encoding="utf-8"))["elements"]}
    fits = json.loads(data_path("neck/anatomy/ligaments.json").read_text(encoding="utf-8"))["levels"]
    return paper, physio, fits


@cache
def _failure_laws() -> dict:
    """The fitted laws through failure (:data:`~mjjoint.law.failure.LAWS_FILE`) per ligament and level."""
    return json.loads(data_path(LAWS_FILE).read_text(encoding="utf-8"))["laws"]


def _law_source(level: str, law) -> str:
    """Which fitted law an element's law through failure is (matched on its parameters among every ligament's):
    ``law:<level>`` (its level's own fit), ``law:pooled`` or ``own law``."""
    found = {(lv, entry["fitted_on"]) for table in _failure_laws().values() for lv, entry in table.items()
             if _same(law.parameters(), [entry[k] for k in FAILURE_FIELDS], len(FAILURE_FIELDS))}
    if (level, "level") in found:
        return f"law:{level}"
    return "law:pooled" if any(fitted == "pooled" for _, fitted in found) else "own law"


@cache
def _disc_factors() -> dict:
    """The physiological neck's per-level disc factors (``mjjoint/data/neck/anatomy/discs.json``)."""
    return {k: v["factor"] for k, v in
            json.loads(data_path("neck/anatomy/discs.json").read_text(encoding="utf-8"))["levels"].items()}


def _source(level: str, name: str, constants) -> str:
    """Which shipped set an element's constants are: ``paper``, ``physio``, ``fit:<level>``, ``disc:<level>`` (the
    physiological disc times the level's factor of discs.json) or ``own``."""
    paper, physio, fits = _known_sets()
    entry = fits.get(level, {}).get(name)
    if entry is not None and _same(constants, entry["constants"]):
        return f"fit:{entry['fitted_on_level']}"
    f = _disc_factors().get(level)
    if name.startswith("disc") and name in physio and f is not None and f != 1.0:
        a = physio[name]
        if _same(constants, [a[0], a[1] * f, a[2] * f, a[3] * f, a[4]]):
            return f"disc:{level}"
    if name in physio and _same(constants, physio[name]):
        return "physio"
    if name in paper and _same(constants, paper[name]):
        return "paper"
    return "own"


def _constants_line(scene: Scene) -> tuple[str, set[str]]:
    """The constants line and the sources of the scene's element constants (:func:`_source`'s, per element)."""
    chain = scene.chain
    found = {(lv, e.name): _source(lv, e.name, e.constants) if e.law is None else _law_source(lv, e.law)
             for lv, joint in zip(chain.level_names, chain.levels, strict=True) for e in joint.elements}
    kinds = set(found.values())
    if kinds == {"paper"}:
        return ("constants: the paper's C7-T1 joint (Eddy 1977 Tables 4.1-4.2) at every level, not fitted to any "
                "level; the paper's joint is 13-23x too stiff against segment tests (docs/VALIDATION.md §4)"), kinds
    parts = []
    through = {k: v for k, v in found.items() if v.startswith("law:")}
    ligaments = {k: v for k, v in found.items() if not k[1].startswith("disc") and k not in through}
    pooled = "fit:pooled" in ligaments.values()  # then C7-T1's own fits are no default: name them too
    own = sorted(f"{lv} {_SHORT.get(n, n)}" for (lv, n), v in ligaments.items()
                 if v == f"fit:{lv}" and (lv != "C7-T1" or pooled))
    if all(v.startswith("fit:") or v == "physio" for v in ligaments.values()):
        parts.append("ligaments: per-level fits on Mattucci's element data (calibration, "
                     "mjjoint/data/neck/anatomy/ligaments.json): "
                     + (", ".join(own) + " on their own level's specimens, " if own else "")
                     + ("the others on the pooled curves of every level" if pooled else "the others the C7-T1 fit"))
    else:
        text = {"paper": "the paper's Table 4.1", "physio": "the physiological C7-T1 joint's",
                "own": "the scene's own (no shipped set matches)"}
        used = sorted(text.get(v, f"the {v[4:]} fit") for v in set(ligaments.values()))
        parts.append("ligaments: " + ", ".join(used))
    if through:
        mine = sorted(f"{lv} {_SHORT.get(n, n)}" for (lv, n), v in through.items() if v == f"law:{lv}")
        rest = sorted({_SHORT.get(n, n) for (lv, n), v in through.items() if v == "law:pooled"})
        parts.append("laws through failure (calibration on Mattucci's full curves, failure included, "
                     f"mjjoint/data/{LAWS_FILE}): " + ", ".join(mine) + " on their own level's curves"
                     + (f", the other levels' {', '.join(rest)} on the pooled curves" if rest else ""))
    discs = {v for k, v in found.items() if k[1].startswith("disc")}
    disc_text = {"paper": "the paper's disc law (Table 4.2 x 0.38/2)",
                 "physio": "the physiological joint's disc (calibrated on C7-T1 flexion segment data only; at the "
                           "other levels an assumption)",
                 "own": "the scene's own disc constants (no shipped set matches)"}
    if any(d.startswith("disc:") for d in discs):
        discs = {d for d in discs if not d.startswith("disc:")} | {"levels"}
        disc_text["levels"] = ("each level's disc calibrated on that level's flexion segment data (C2-C3: C3-C4's; "
                               "mjjoint/data/neck/anatomy/discs.json), extension a prediction")
    parts.append("discs: " + "; ".join(disc_text.get(d, d) for d in sorted(discs)))
    return "constants: " + "; ".join(parts), kinds


def _tested_line(scene: Scene) -> str:
    given = [e.tested_range is not None or e.law is not None
             for j in scene.chain.levels for e in j.elements if e.kind == "tension"]
    if all(given):
        return ("tested ranges: every ligament's own, as the scene states it (its fit's data; a law through failure "
                "to its failure deflection)")
    if not any(given):
        return "tested ranges: the paper's Appendix C 0-0.05 in for every ligament (the scene states none)"
    return "tested ranges: the scene's where it states one, else the paper's Appendix C 0-0.05 in"


def _lower_neck(scene: Scene) -> str:
    chain, o = scene.chain, scene.options
    names = chain.level_names
    facets = {"osculating circles" if isinstance(j.t1_facet, Circle) and isinstance(j.c7_facet, Circle)
              else "polynomial curves" for j in chain.levels}
    velocity = f"velocity term on ({o.velocity_form})" if o.velocity_enabled else "velocity term off"
    contact = ("unilateral (--facet contact: open where they would pull, F8 >= 0)" if scene.facet == "contact"
               else "bilateral, as the paper's (F8 < 0 where they would separate: warned)")
    own = sorted({f"{e.name} {e.element_model}" for j in chain.levels for e in j.elements
                  if e.element_model not in (None, o.element_model)})
    model = f"{o.element_model} element model" + (f", of their own: {', '.join(own)}" if own else "")
    return (f"lower neck: {len(names)} levels {names[0]} ... {names[-1]} (Eddy's joint per level, "
            f"{model}); facets: {' and '.join(sorted(facets))}, {contact}; slack rule "
            f"{'on' if o.slack else 'off'}; {velocity}")


def _fitted_on(model: mujoco.MjModel, sources: set[str]) -> str:
    """What the scene's ``mjjoint_fitted_on`` names; without one, whether the constants' ``sources``
    (:func:`_constants_line`'s) are a shipped calibration (a per-level fit or the physiological joint, both fitted
    on element or segment data), so that this line and the constants line never contradict each other."""
    if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TEXT, FITTED_ON) < 0:
        if any(s == "physio" or s.startswith("fit:") for s in sources):
            return ("calibration data: the shipped fits the constants line names (recognised from the constants; the "
                    "scene itself names none: no mjjoint_fitted_on)")
        return "calibration data named by the scene: none (no mjjoint_fitted_on)"
    names = [s for s in model.text(FITTED_ON).data.split(FITTED_ON_SEPARATOR) if s]
    return "calibration data named by the scene (fit, never proof): " + ", ".join(names)


def _shipped_head() -> Head:
    return parse_head(json.loads(data_path("neck/head.json").read_text(encoding="utf-8")))


def _shipped_two_joint_head() -> Head:
    return parse_head(json.loads(data_path(TWO_JOINT_HEAD).read_text(encoding="utf-8")))


def _close(a: Head, b: Head) -> bool:
    x = [a.mass, *a.inertia, *a.com, *a.upper_neck.row()]
    y = [b.mass, *b.inertia, *b.com, *b.upper_neck.row()]
    return len(x) == len(y) and all(math.isclose(u, v, rel_tol=1e-9, abs_tol=1e-12) for u, v in zip(x, y, strict=True))


def _head_lines(head: Head, muscled: bool = False) -> list[str]:
    shipped = _close(head, _shipped_head())
    held = ("no preload: the muscles hold the head upright at rest" if muscled
            else "a constant preload holds the head upright at rest")
    un = head.upper_neck
    if un.lumped:
        law = un.laws[0]
        source = "the mean of Nightingale et al. 2002 (female O-C2)" if shipped else "the scene's own curve"
        damping = "no damping (none verified)" if law.damping == 0.0 else f"damping {law.damping:g} N m s/rad"
        neck = [f"C0-C2: one lumped bilinear hinge from {source}, to {law.tested_moment:g} N m, extrapolated beyond; "
                f"{damping}; {held}"]
    else:
        calibrated = _close(head, _shipped_two_joint_head())
        source = ("calibrated on the mean O-C2 curve of Nightingale et al. 2002/2007, split by Panjabi et al. 1988's "
                  "ROM ratio (mjjoint/data/neck/upper_neck)" if calibrated else "the scene's own curves")
        damping = ", ".join("no damping (none verified)" if un.law(j).damping == 0.0 else
                            f"{j} damping {un.law(j).damping:g} N m s/rad" for j in un.joints)
        neck = [f"upper neck: C0-C1 and C1-C2 hinges with C1 a body (AMMR mass properties and joint places), "
                f"{source}, to {un.law('C0C1').tested_moment:g} / {un.law('C1C2').tested_moment:g} N m, "
                f"extrapolated beyond; {damping}; "
                f"{'no preloads: the muscles hold' if muscled else 'constant preloads hold'} the head and C1 upright "
                "at rest"]
    return [*neck,
            ("head: AMMR mass and inertia; centre of mass partly assumed (mjjoint/data/neck/README.md)" if shipped
             else f"head: the scene's own ({head.mass:g} kg; not the shipped mjjoint/data/neck/head.json)")]


def scene_assumptions(scene: Scene) -> list[str]:
    """The assumption lines of an impact summary for ``scene`` (a head–neck scene), derived from it."""
    head = read_head(scene.model)
    constants, sources = _constants_line(scene)
    muscles = read_muscles(scene.model)
    first = ("passive neck: no muscles (the NBDL volunteers were tensed)" if muscles is None else
             f"muscled neck: {muscles.actuators.size} MuJoCo muscle actuators (HYOID 1.2's left-right pairs in the "
             f"sagittal plane, docs/CHAIN.md section 10), baselines balanced at home around the co-contraction "
             f"{muscles.level:g}, a stretch reflex (delay {muscles.reflex.delay:g} s, gain {muscles.reflex.gain:g}, "
             f"threshold {muscles.reflex.threshold:g} L0); level and gain calibrated on the NBDL 15 g mean pulse")
    return [first,
            _lower_neck(scene), constants, _tested_line(scene), _fitted_on(scene.model, sources),
            *(_head_lines(head, muscles is not None) if head is not None else []),
            "T1's translation applied at the model's T1 frame origin (the NBDL mount's position is not in the public "
            "copy); the pulse's accelerations taken as laboratory-frame and kinematic"]
