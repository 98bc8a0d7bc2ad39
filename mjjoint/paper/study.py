"""Eddy's Chapter V on the default joint: the cases, the figures and the claims checked (``mjjoint paper-study``).

The reference solver runs the load history on the default joint in the paper's
component model (slack off): α = −22° and −35°, each with the velocity term (the
project's dissipative form, MODEL.md §9) and without it, and α = −22° with the paper's
own x·ẋ form, which is hazard-affected on this geometry (§9) and shown for reference
only. It writes Figs 5.1–5.6 and ``claims.md``, which states for each qualitative
claim of sections 5.2–5.3 the numbers, the rule and the verdict the rule gives.

Each case has one line style in every figure (:data:`CASE_STYLES`: −22° blue, −35°
red, the x·ẋ run grey; solid without the velocity term, dashed with it, dotted the
paper's form). The velocity variants differ by about 1 % or less, within a line width,
so Figs 5.2 and 5.4–5.6 have under each panel one of every case's difference from the
case without the velocity term.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mjjoint import units as unit_conversion
from mjjoint.resources import DEFAULT_JOINT, DEFAULT_JOINT_M35
from mjjoint.units import SI, US

Columns = Mapping[str, np.ndarray]

#: Verdicts.
HOLDS, WEAK, FAILS = "holds", "holds only weakly", "does not hold"
#: Rotation "small": holds up to 2°, only weakly up to the 5° small-angle limit of the reference.
SMALL_ROTATION_DEG = (2.0, 5.0)
#: Velocity term "marked" on contact motion: its relative change at least 5× that of γ, and
#: at least 5 % of the motion; only weakly if it is merely larger than γ's.
MARKED_RATIO, MARKED_CHANGE = 5.0, 0.05
#: −35° contact motion "greater": the smaller ratio (−35°/−22°) of the two frames ≥ 1.05, and
#: the curve shapes "similar": every coordinate's correlation ≥ 0.95; only weakly if ≥ 1.
GREATER_RATIO, SIMILAR_SHAPE = 1.05, 0.95
#: −35° slope "slightly steeper" up to 80 ms: ratio ≥ 1.02 with both fits "nearly linear"
#: (R² ≥ 0.99); only weakly if the ratio is ≥ 1 or a fit is less linear.
STEEPER_RATIO, LINEAR_R2 = 1.02, 0.99
#: −35° "flattens, −22° does not": the slope ratio (late/early) of −22° exceeds −35°'s by ≥ 0.2;
#: only weakly by ≥ 0.05.
FLATTEN_GAP = (0.2, 0.05)
#: The paper's windows [s]: "up to 80 ms", and after the flattening (to the end of the ramp).
EARLY, LATE = (0.0, 0.080), (0.120, 0.200)

#: Length unit of each unit system's columns.
LENGTH_UNITS = {US: "in", SI: "m"}
#: Contact-point coordinates, in the T1 facet frame and in the C7 frame.
CONTACT = ("x23", "y23", "x32", "y32")
FRAMES = {"T1 facet": ("x23", "y23"), "C7": ("x32", "y32")}


@dataclass(frozen=True)
class Case:
    """One run of the study: the joint file, physics options and a legend label."""

    key: str
    joint_file: str
    options: dict
    label: str


PAPER = {"element_model": "component", "slack": False}
CASES = (Case("m22_novel", DEFAULT_JOINT, PAPER | {"velocity_enabled": False}, "−22°, without velocity term"),
         Case("m22_vel", DEFAULT_JOINT, PAPER | {"velocity_enabled": True, "velocity_form": "dissipative"},
              "−22°, with velocity term"),
         Case("m22_xxdot", DEFAULT_JOINT, PAPER | {"velocity_enabled": True, "velocity_form": "x_xdot"},
              "−22°, paper's form x_xdot (hazard-affected, MODEL.md §9)"),
         Case("m35_novel", DEFAULT_JOINT_M35, PAPER | {"velocity_enabled": False}, "−35°, without velocity term"),
         Case("m35_vel", DEFAULT_JOINT_M35, PAPER | {"velocity_enabled": True, "velocity_form": "dissipative"},
              "−35°, with velocity term"))

#: Line style of each case, the same in every figure (thick solid under thinner broken lines).
CASE_STYLES = {"m22_novel": dict(color="C0", linestyle="-", linewidth=2.6, alpha=0.85),
               "m22_vel": dict(color="C9", linestyle="--", linewidth=1.6),
               "m22_xxdot": dict(color="0.35", linestyle=":", linewidth=2.0),
               "m35_novel": dict(color="C3", linestyle="-", linewidth=2.6, alpha=0.7),
               "m35_vel": dict(color="C1", linestyle="--", linewidth=1.6)}


@dataclass(frozen=True)
class Claim:
    """One qualitative claim of the paper, the numbers computed for it, the rule and the verdict."""

    title: str
    numbers: str
    rule: str
    verdict: str


def grade(value: float, holds: float, weakly: float, *, below: bool = False) -> str:
    """The verdict for ``value``: holds at ``holds`` or beyond, only weakly at ``weakly`` or beyond.

    With ``below`` the claim holds for values at or under the thresholds instead.
    """
    sign = -1.0 if below else 1.0
    if sign * value >= sign * holds:
        return HOLDS
    return WEAK if sign * value >= sign * weakly else FAILS


def _fit(cols: Columns, window: tuple[float, float]) -> tuple[float, float]:
    """Least-squares slope of γ [deg/s] over ``window`` and the fit's R²."""
    t, g = np.asarray(cols["t"]), np.asarray(cols["gamma_deg"])
    inside = (t >= window[0] - 1e-12) & (t <= window[1] + 1e-12)
    slope, intercept = np.polyfit(t[inside], g[inside], 1)
    residual = g[inside] - (slope * t[inside] + intercept)
    spread = np.sum((g[inside] - g[inside].mean()) ** 2)
    return float(slope), float(1.0 - np.sum(residual**2) / spread) if spread > 0 else 1.0


def _motion(cols: Columns, name: str) -> np.ndarray:
    """The change of a column from its t = 0 value."""
    values = np.asarray(cols[name])
    return values - values[0]


def relative_change(with_term: Columns, without: Columns, name: str) -> float:
    """max |Δ(with) − Δ(without)| / max |Δ(without)|, Δ the motion from t = 0 (γ starts at 0)."""
    a, b = _motion(with_term, name), _motion(without, name)
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def frame_motion(cols: Columns, frame: str) -> float:
    """Largest distance the contact point moves from its t = 0 place in a frame."""
    u, v = (_motion(cols, c) for c in FRAMES[frame])
    return float(np.max(np.hypot(u, v)))


#: The four cases the claims are judged on (the x·ẋ case is only quoted).
JUDGED = ("m22_novel", "m22_vel", "m35_novel", "m35_vel")


def claims(runs: Mapping[str, Columns], length_unit: str) -> list[Claim]:
    """The claims of sections 5.2–5.3 judged on the runs.

    Parameters
    ----------
    runs : mapping of case key (:data:`CASES`) to result columns
        The cases of :data:`JUDGED` are needed; ``m22_xxdot`` is quoted where present.
    length_unit : str
        Unit of the contact-point columns, for the text.

    Returns
    -------
    list of Claim
    """
    return [_rotation_small(runs), _velocity_effect(runs), _contact_m35(runs, length_unit), _early_slope(runs),
            _flattening(runs)]


def _rotation_small(runs: Mapping[str, Columns]) -> Claim:
    peak = {key: float(np.max(np.abs(runs[key]["gamma_deg"]))) for key in JUDGED}
    worst = max(peak, key=peak.get)
    return Claim("Rotation is small (5.2, 5.3)",
                 f"largest |γ| {peak[worst]:.3f}° ({_label(worst)}); at the end of the input: "
                 + "; ".join(f"{_label(k)}: {runs[k]['gamma_deg'][-1]:.3f}°" for k in JUDGED),
                 f"holds if largest |γ| ≤ {SMALL_ROTATION_DEG[0]:g}°, only weakly if ≤ {SMALL_ROTATION_DEG[1]:g}° "
                 "(small-angle limit)",
                 grade(peak[worst], *SMALL_ROTATION_DEG, below=True))


def _velocity_effect(runs: Mapping[str, Columns]) -> Claim:
    m22, m22v = runs["m22_novel"], runs["m22_vel"]
    rot = relative_change(m22v, m22, "gamma_deg")
    contact = {c: relative_change(m22v, m22, c) for c in CONTACT}
    largest = max(contact.values())
    ratio = largest / rot
    verdict = grade(ratio, MARKED_RATIO, 1.0)
    if verdict == HOLDS and largest < MARKED_CHANGE:
        verdict = WEAK
    numbers = (f"relative change with the velocity term (dissipative form): γ {100 * rot:.2f} %; "
               + ", ".join(f"{c} {100 * v:.2f} %" for c, v in contact.items())
               + f"; largest contact change / γ change = {ratio:.2f}")
    if "m22_xxdot" in runs:
        xx = runs["m22_xxdot"]
        numbers += (f"; for reference, the paper's x·ẋ form (hazard-affected: growing mode "
                    f"{xx['growth_rate'][0]:.0f} /s at t = 0): γ {100 * relative_change(xx, m22, 'gamma_deg'):.2f} "
                    f"%, contact up to {100 * max(relative_change(xx, m22, c) for c in CONTACT):.2f} %")
    return Claim("The velocity term changes contact-point motion much more than rotation (5.2, −22°)", numbers,
                 f"holds if the ratio ≥ {MARKED_RATIO:g} and the contact change ≥ {100 * MARKED_CHANGE:g} %, "
                 "only weakly if the ratio ≥ 1",
                 verdict)


def _contact_m35(runs: Mapping[str, Columns], length_unit: str) -> Claim:
    m22, m35 = runs["m22_novel"], runs["m35_novel"]
    travel = {f: (frame_motion(m35, f), frame_motion(m22, f)) for f in FRAMES}
    smaller = min(a / b for a, b in travel.values())
    shape = {c: float(np.corrcoef(_motion(m35, c), _motion(m22, c))[0, 1]) for c in CONTACT}
    verdict = grade(smaller, GREATER_RATIO, 1.0)
    if verdict == HOLDS and min(shape.values()) < SIMILAR_SHAPE:
        verdict = WEAK
    return Claim("−35° has the larger contact-point motion, with curves of similar shape (5.3, no velocity)",
                 "largest contact-point travel −35° / −22°: "
                 + ", ".join(f"{f} frame {a:.4g} / {b:.4g} {length_unit} = {a / b:.3f}"
                             for f, (a, b) in travel.items())
                 + "; shape correlation " + ", ".join(f"{c} {v:.4f}" for c, v in shape.items()),
                 f"holds if the smaller ratio ≥ {GREATER_RATIO:g} and every correlation ≥ {SIMILAR_SHAPE:g}, "
                 "only weakly if the smaller ratio ≥ 1",
                 verdict)


def _early_slope(runs: Mapping[str, Columns]) -> Claim:
    (s35, r35), (s22, r22) = _fit(runs["m35_novel"], EARLY), _fit(runs["m22_novel"], EARLY)
    verdict = grade(s35 / s22, STEEPER_RATIO, 1.0)
    if verdict == HOLDS and min(r35, r22) < LINEAR_R2:
        verdict = WEAK
    return Claim(f"Up to {EARLY[1] * 1e3:.0f} ms the −35° rotation is slightly steeper, both nearly linear "
                 "(5.3, no velocity)",
                 f"slope of γ over {window_text(EARLY)}: −35° {s35:.3f} °/s (R² {r35:.4f}), −22° {s22:.3f} °/s "
                 f"(R² {r22:.4f}); ratio {s35 / s22:.3f}",
                 f"holds if the ratio ≥ {STEEPER_RATIO:g} and both R² ≥ {LINEAR_R2:g}, only weakly if the ratio ≥ 1",
                 verdict)


def _flattening(runs: Mapping[str, Columns]) -> Claim:
    late = {key: slope_ratio(runs[key]) for key in JUDGED}
    gap = late["m22_novel"] - late["m35_novel"]
    return Claim(f"After ≈ {EARLY[1] * 1e3:.0f} ms the −35° rotation flattens while the −22° one does not (5.3)",
                 f"slope ratio {window_text(LATE)} over {window_text(EARLY)}: "
                 + "; ".join(f"{_label(k)}: {v:.3f}" for k, v in late.items())
                 + f"; −22° minus −35° (no velocity) {gap:+.3f}",
                 f"holds if −22°'s ratio exceeds −35°'s by ≥ {FLATTEN_GAP[0]:g}, only weakly by ≥ {FLATTEN_GAP[1]:g}",
                 grade(gap, *FLATTEN_GAP))


def slope_ratio(cols: Columns) -> float:
    """Slope of γ over :data:`LATE` divided by its slope over :data:`EARLY` (1: no flattening)."""
    return _fit(cols, LATE)[0] / _fit(cols, EARLY)[0]


def _label(key: str) -> str:
    return next(c.label for c in CASES if c.key == key)


def window_text(window: tuple[float, float]) -> str:
    return f"{window[0] * 1e3:.0f}–{window[1] * 1e3:.0f} ms"


def in_units(columns: Columns, from_units: str, to_units: str) -> dict[str, np.ndarray]:
    """A run's columns with what the study shows (the loads, the contact-point coordinates, F8 and the
    damping eigenvalue) converted between unit systems; angles, rates and counts are the same in both."""
    out = dict(columns)
    if from_units == to_units:
        return out
    scale = {**dict.fromkeys(("F13", "F23", "F8"), unit_conversion.factor(1, 0, from_units, to_units)),
             "M3": unit_conversion.factor(1, 1, from_units, to_units),
             **dict.fromkeys(CONTACT, unit_conversion.factor(0, 1, from_units, to_units)),
             "damping_min_eig": unit_conversion.factor(1, -1, from_units, to_units)}
    for name, f in scale.items():
        if name in out:
            out[name] = np.asarray(out[name], dtype=float) * f
    return out


def hazard_notes(runs: Mapping[str, Columns], units: str = "lb-in-s") -> list[str]:
    """A line per run whose quasi-static rate problem has a growing mode (MODEL.md §9); the damping eigenvalue
    in N·s/m and the rate in 1/s, as everywhere else, whatever ``units`` the runs are in."""
    to_si = unit_conversion.factor(1, -1, units, unit_conversion.SI)  # force·time/length: as a stiffness
    notes = []
    for key, cols in runs.items():
        growing = np.asarray(cols["growth_rate"]) > 0.0
        if growing.any():
            i = int(np.argmax(growing))
            rate, dt = float(cols["growth_rate"][i]), float(cols["t"][1] - cols["t"][0])
            notes.append(f"{_label(key)}: growing mode at {growing.sum()} of {growing.size} steps; first at t = "
                         f"{1e3 * cols['t'][i]:g} ms, where the damping matrix has smallest eigenvalue "
                         f"{to_si * cols['damping_min_eig'][i]:.4g} N s/m and the "
                         f"mode grows at {rate:.0f} /s (time constant {1e3 / rate:.2f} ms against dt "
                         f"{1e3 * dt:g} ms): not a converged solution, quoted for reference only")
    return notes


def claims_text(found: list[Claim], loads_path: Path, notes: list[str]) -> str:
    """``claims.md``: the setting, then each claim with its numbers, rule and verdict."""
    lines = ["# Eddy (1977) Chapter V: the qualitative claims, checked", "",
             f"Default joint (MODEL.md §12), reference solver, component model, slack off; input "
             f"`{loads_path.name}`. Velocity term: the project's dissipative form A5·max(x,0)·ẋ; the paper's "
             "x·ẋ form is hazard-affected on this geometry (MODEL.md §9) and only quoted. Relative changes "
             "compare motions from t = 0; verdicts follow the stated rules (mjjoint/paper/study.py).", ""]
    for k, c in enumerate(found, start=1):
        lines += [f"## {k}. {c.title}: {c.verdict}", "", f"- numbers: {c.numbers}", f"- rule: {c.rule}", ""]
    if notes:
        lines += ["## Hazard (MODEL.md §9)", ""] + [f"- {n}" for n in notes] + [""]
    return "\n".join(lines)


def figures(runs: Mapping[str, Columns], out: Path, units: str) -> list[Callable[[], Path]]:
    """The six figures, each as a call that writes it."""
    from mjjoint.output import plots

    def pick(*keys: str) -> dict[str, Columns]:
        return {_label(k): runs[k] for k in keys if k in runs}

    styles = {_label(k): style for k, style in CASE_STYLES.items()}
    m22, m35 = _label("m22_novel"), _label("m35_novel")
    marks = (EARLY[1] * 1e3,)
    return [
        lambda: plots.loads_figure(runs["m22_novel"], out / "fig5_1_loads.png", units=units,
                                   title="Fig. 5.1: input loads and moment (proposed, MODEL.md §13)"),
        lambda: plots.rotation_figure(pick("m22_novel", "m22_vel", "m22_xxdot"), out / "fig5_2_rotation_m22.png",
                                      title="Fig. 5.2: angle of rotation, −22° case", marks_ms=marks,
                                      styles=styles, difference_from=m22),
        lambda: plots.contact_figure(pick("m22_novel"), out / "fig5_3_contact_m22_novel.png", units=units,
                                     title="Fig. 5.3: contact-point coordinates without velocity dependence, −22°",
                                     styles=styles),
        lambda: plots.contact_figure(pick("m22_novel", "m22_vel", "m22_xxdot"), out / "fig5_4_contact_m22_vel.png",
                                     units=units,
                                     title="Fig. 5.4: contact-point coordinates with velocity dependence, −22°",
                                     styles=styles, difference_from=m22),
        lambda: plots.rotation_figure(pick("m35_novel", "m35_vel", "m22_novel"), out / "fig5_5_rotation_m35.png",
                                      title="Fig. 5.5: angle of rotation, −35° case (−22° for comparison)",
                                      marks_ms=marks, styles=styles, difference_from=m35),
        lambda: plots.contact_figure(pick("m35_novel", "m35_vel", "m22_novel"), out / "fig5_6_contact_m35.png",
                                     units=units,
                                     title="Fig. 5.6: contact-point coordinates, −35° case (−22° for comparison)",
                                     styles=styles, difference_from=m35),
    ]
