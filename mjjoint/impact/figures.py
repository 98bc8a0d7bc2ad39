"""The figures of an impact run (matplotlib PNGs): kinematics, criteria, per-level rotations, element margins.

Every time history is drawn over the whole event: the whole run and, where the NBDL corridors are drawn, the
volunteers' whole test (a run that stopped early, diverged, ends before them, its stop marked). The time past the
validity horizon is shaded (not results) but stays on the axes: each y-axis shows the whole run and the corridors
at full height (:func:`fit_y`), unless what lies past the horizon is a blow-up :data:`LEAVE_FACTOR` times the span
of the results, which then leaves the axes with a note saying where it goes. Each figure's title names the scene
and the pulse (:func:`run_title`). Layouts are matplotlib's constrained layout, one legend per figure below the
panels. Each function saves its PNG and returns the figure.
"""

from __future__ import annotations

import textwrap
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from mjjoint.impact.criteria import load_criteria, nic, nij
from mjjoint.impact.failure import FAILURE_GROUPS
from mjjoint.impact.validity import horizon, rows_before
from mjjoint.impact.volunteers import CHANNELS, SEVERITIES, Volunteers
from mjjoint.units import STANDARD_GRAVITY

__all__ = ["HEAD_X_NOTE", "LEAVE_FACTOR", "criteria_figure", "fit_y", "kinematics_figure", "levels_figure",
           "margins_figure", "run_title", "volunteers_figure"]

SHADE_COLOR = "gold"
"""The colour of the time past the validity horizon (a pale wash: no curve or fill of any figure uses it)."""

STOP_COLOR = "crimson"
"""The colour of the line where a diverged run was stopped."""

LEAVE_FACTOR = 1000.0
"""A curve past the horizon whose span exceeds this many times the span of the results (and corridors) leaves the
axes (a blow-up would otherwise flatten everything else); anything less is shown whole."""

HEAD_X_NOTE = ("volunteers not overlaid here: this corridor's head x is relative to the sled; the volunteers' head x "
               "and z relative to T1, with their ARCGen corridors, are in volunteers.png")
"""Why the head x displacement panel shows the model alone."""


def run_title(info: dict) -> str:
    """The scene and the pulse of a run's summary ``info`` (its ``scene`` and ``pulse``), for a figure's title."""
    scene = Path(str(info.get("scene", "scene"))).name
    pulse = str(info.get("pulse", "pulse"))
    shipped = [s for s in SEVERITIES.values() if (Path(pulse).parent.name, Path(pulse).name) ==
               (Path(s.folder).name, Path(s.pulse).name)]
    if shipped:
        pulse = f"the NBDL {shipped[0].label} frontal pulse (volunteers' mean T1)"
    elif not pulse.startswith("NBDL"):
        pulse = f"the pulse {Path(pulse).name}"
    return f"{scene} in {pulse}"


def fit_y(ax: Axes, shown: list[np.ndarray], core: list[np.ndarray] | None = None, pad: float = 0.08) -> str | None:
    """Scale ``ax``'s y-axis to the finite values of ``shown`` (the whole run, the corridors), ``pad`` of their
    span either side; where they are all equal, a small span about them. Where ``core`` (the rows before the
    horizon, the corridors) is given and ``shown`` spans more than :data:`LEAVE_FACTOR` times its span, the axis
    is scaled to ``core`` instead and the extreme that leaves it is returned as a note (else None)."""
    def limits(values: list[np.ndarray]) -> tuple[float, float] | None:
        finite = np.concatenate([np.asarray(v, dtype=float).ravel() for v in values])
        finite = finite[np.isfinite(finite)]
        return None if finite.size == 0 else (float(finite.min()), float(finite.max()))

    whole = limits(shown)
    if whole is None:
        return None
    lo, hi = whole
    note = None
    inner = limits(core) if core is not None else None
    if inner is not None and hi - lo > LEAVE_FACTOR * max(inner[1] - inner[0], 1e-12 * max(1.0, abs(inner[1]))):
        far = hi if abs(hi - inner[1]) >= abs(lo - inner[0]) else lo
        note = f"past the horizon the model reaches {far:.3g}: off the axes"
        lo, hi = inner
    span = hi - lo
    if span <= 1e-12 * max(1.0, abs(hi)):
        span = max(abs(hi), 1.0) * 0.1
        lo, hi = lo - span / 2, hi + span / 2
    ax.set_ylim(lo - pad * span, hi + pad * span)
    if note is not None:
        ax.text(0.99, 0.98, note, transform=ax.transAxes, ha="right", va="top", fontsize=7, color="0.3")
    return note


@dataclass(frozen=True)
class _Frame:
    """The time frame of a run's figures [s]: the run's last row, the horizon (None: valid to the end), where a
    diverged run stopped (None: it did not), and the axes' end (the run's or the corridors', the later)."""

    run_end: float
    until: float | None
    stopped: float | None
    axis_end: float

    @classmethod
    def of(cls, t: np.ndarray, info: dict, corridors: dict[str, np.ndarray] | None = None) -> _Frame:
        run_end = float(t[-1])
        stopped = info.get("stopped_at_s") if info.get("diverged") else None
        axis_end = max(run_end, 1.04 * (stopped or 0.0), float(corridors["t"][-1]) if corridors is not None else 0.0)
        return cls(run_end, horizon(info["validity"]), stopped, axis_end)

    def decorate(self, ax: Axes, xlabel: bool = True) -> None:
        """Shade the time past the horizon up to the run's end, mark a diverged run's stop, set the time axis."""
        if self.until is not None and self.until < self.run_end:
            ax.axvspan(self.until * 1e3, self.run_end * 1e3, color=SHADE_COLOR, alpha=0.15, lw=0,
                       label=f"past the validity horizon ({self.until * 1e3:.1f} ms): not results")
        if self.stopped is not None:
            ax.axvline(self.stopped * 1e3, color=STOP_COLOR, lw=1.2, ls="-.",
                       label=f"run stopped: diverged at {self.stopped * 1e3:.1f} ms")
        ax.set_xlim(0.0, self.axis_end * 1e3)
        if xlabel:
            ax.set_xlabel("t [ms]")


def _figure_legend(fig: Figure, axes, ncol: int = 4) -> None:
    """One legend for all ``axes`` (each label once), below the panels, outside every curve (constrained layout
    makes room). The callers give every labelled curve its own colour, so no two entries of a legend share one."""
    seen: dict[str, object] = {}
    for ax in axes:
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            seen.setdefault(label, handle)
    if seen:
        fig.legend(list(seen.values()), list(seen), loc="outside lower center", ncol=ncol, fontsize=8)


_CAUSES = {"off_branch": "past the rising branch of its law",
           "failure": "past the mean failure force of its level's tests",
           "rotation": "past the level rotation limit (chain collapse)"}
"""The horizon's causes (:mod:`mjjoint.impact.validity` kinds), in words."""


def _quantity(value: float, unit: str) -> str:
    """``value`` in ``unit``, a length in mm."""
    return f"{value * 1e3:.3g} mm" if unit == "m" else f"{value:.4g} {unit}"


def _facts(info: dict, frame: _Frame) -> list[str]:
    """What bounds the run's results, in words: the horizon and its cause, a diverged run's stop and its reason."""
    limited = info["validity"].get("limited_by") or {}
    if frame.until is None:
        lines = [f"valid to the end of the run ({frame.run_end * 1e3:.1f} ms)"]
    elif limited.get("kind") in _CAUSES:
        lines = [f"validity horizon {frame.until * 1e3:.1f} ms: {limited['subject'].replace('_', ' ')} "
                 f"{_quantity(limited['value'], limited['unit'])}, {_CAUSES[limited['kind']]} "
                 f"({_quantity(limited['limit'], limited['unit'])})"]
    else:
        lines = [f"validity horizon {frame.until * 1e3:.1f} ms: {limited.get('text', 'the run diverged')}"]
    if frame.stopped is not None:
        lines.append(f"the run stopped, diverged, at {frame.stopped * 1e3:.1f} ms: {info.get('stop_reason', '')}")
    return lines


def _results_inset(ax: Axes, t: np.ndarray, values: np.ndarray, frame: _Frame,
                   corridors: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None) -> None:
    """A magnified view of the results (the rows before the horizon and a little past it) inside ``ax``, where a
    horizon cuts the run: the whole event's scale leaves them a few pixels high. ``corridors``: time [s], lower,
    mean, upper."""
    if frame.until is None:
        return
    end = min(frame.until * 1.15, frame.run_end)
    inset = ax.inset_axes((0.06, 0.5, 0.36, 0.42))
    keep = t <= end
    shown = [values[t <= frame.until]]
    if corridors is not None:
        tc, lower, mean, upper = corridors
        near = tc <= end
        inset.fill_between(tc[near] * 1e3, lower[near], upper[near], color="0.85")
        inset.plot(tc[near] * 1e3, mean[near], color="0.4", lw=1)
        shown += [lower[tc <= frame.until], upper[tc <= frame.until]]
    inset.plot(t[keep] * 1e3, values[keep], color="C0", lw=1.5)
    inset.axvspan(frame.until * 1e3, end * 1e3, color=SHADE_COLOR, alpha=0.15, lw=0)
    inset.set_xlim(0.0, end * 1e3)
    fit_y(inset, shown)
    inset.tick_params(labelsize=7)
    inset.set_title(f"the results: to the horizon ({frame.until * 1e3:.1f} ms)", fontsize=7)


def kinematics_figure(c: dict[str, np.ndarray], corridors: dict[str, np.ndarray] | None, path: Path,
                      info: dict) -> Figure:
    """The head against the NBDL corridors (where given; those panels span the volunteers' whole test), the head's x
    displacement relative to T1 (the model alone: :data:`HEAD_X_NOTE`), the upper-neck forces and moment, each on
    its own axis (these over the run), and what bounds the results (the horizon of the summary ``info``, a diverged
    run's stop)."""
    fig = Figure(figsize=(15, 8), layout="constrained")
    fig.suptitle(f"{run_title(info)}: head kinematics and upper-neck loads", fontsize=11)
    axes = fig.subplots(2, 3)
    t = c["t"] * 1e3
    frame = _Frame.of(c["t"], info, corridors)  # the panels with the volunteers: their whole test
    own = _Frame.of(c["t"], info)  # the model's alone: the run
    w = slice(rows_before(c["t"], frame.until))  # the rows before the horizon
    panels = [("head rotation (flexion +) [deg]", c["head_rot_deg"], "head_rot_deg"),
              ("head CG x acceleration, laboratory axes [g]", c["head_ax"] / STANDARD_GRAVITY, "head_ax_g"),
              ("head CG x displacement relative to T1 [mm] (model only)",
               (c["head_x_rel_T1"] - c["head_x_rel_T1"][0]) * 1e3, None)]
    for ax, (title, values, key) in zip(axes[0], panels, strict=True):
        shown, core = [values], [values[w]]
        if corridors is not None and key is not None:
            tc = corridors["t"] * 1e3
            ax.fill_between(tc, corridors[f"{key}.lower"], corridors[f"{key}.upper"], color="0.85",
                            label="NBDL volunteers, mean ± 1 SD")
            ax.plot(tc, corridors[f"{key}.mean"], color="0.4", lw=1, label="NBDL mean")
            full = [corridors[f"{key}.lower"], corridors[f"{key}.upper"]]
            shown, core = shown + full, core + full
        ax.plot(t, values, color="C0", lw=1.5, label="model (passive)")
        (frame if corridors is not None and key is not None else own).decorate(ax)
        fit_y(ax, shown, core)
        ax.set_title(title, fontsize=9)
        if key == "head_rot_deg":
            _results_inset(ax, c["t"], values, frame, None if corridors is None else
                           tuple(corridors[k] for k in ("t", f"{key}.lower", f"{key}.mean", f"{key}.upper")))
    ax = axes[1, 0]
    ax.plot(t, c["Fz"], color="C1", label="Fz (tension +)")
    ax.plot(t, c["Fx"], color="C2", label="Fx")
    ax.axhline(0.0, color="0.7", lw=0.6)
    own.decorate(ax)
    fit_y(ax, [c["Fz"], c["Fx"]], [c["Fz"][w], c["Fx"][w]])
    ax.set_ylabel("force [N]")
    ax.set_title("upper-neck forces at the occipital condyles, head axes (SAE J211)", fontsize=9)
    ax = axes[1, 1]
    ax.plot(t, c["My"], color="C4", label="My (flexion +)")
    ax.axhline(0.0, color="0.7", lw=0.6)
    own.decorate(ax)
    fit_y(ax, [c["My"]], [c["My"][w]])
    ax.set_ylabel("moment [N m]")
    ax.set_title("upper-neck moment at the occipital condyles (SAE J211)", fontsize=9)
    ax = axes[1, 2]
    ax.axis("off")
    text = [*_facts(info, frame), "head x displacement: " + HEAD_X_NOTE]
    ax.text(0.0, 1.0, "\n\n".join(textwrap.fill(line, 62) for line in text), transform=ax.transAxes, va="top",
            fontsize=8)
    _figure_legend(fig, axes.flat)
    fig.savefig(path, dpi=110)
    return fig


def criteria_figure(c: dict[str, np.ndarray], info: dict, path: Path) -> Figure:
    """Time histories a safety engineer reads: head angle, angular velocity, mass-centre acceleration, the
    upper-neck Fx, Fz, My, Nij(t) with its modes and NIC(t); the time after the horizon shaded, the maxima those of
    the summary ``info`` (before it), marked."""
    frame = _Frame.of(c["t"], info)
    until = frame.until
    intercepts, settings = load_criteria()
    n = nij(c["t"], c["Fz"], c["My"], intercepts)
    fig = Figure(figsize=(12, 11), layout="constrained")
    fig.suptitle(f"{run_title(info)}: injury criteria", fontsize=11)
    axes = fig.subplots(4, 2, sharex=True)
    t = c["t"] * 1e3
    w = slice(rows_before(c["t"], until))  # the rows before the horizon
    # colours: the unlabelled single curves C0; every legend entry its own (X, Z; the Nij modes; NIC)
    simple = [("head angle change (flexion +) [deg]", ((c["head_rot_deg"], None, "C0"),)),
              ("head angular velocity (flexion +) [rad/s]", ((c["head_omega"], None, "C0"),)),
              ("head CG acceleration, laboratory axes [g]", ((c["head_ax"] / STANDARD_GRAVITY, "X (anterior)", "C1"),
                                                              (c["head_az"] / STANDARD_GRAVITY, "Z (superior)", "C2"))),
              ("upper-neck Fx (head axes) [N]", ((c["Fx"], None, "C0"),)),
              ("upper-neck Fz (tension +) [N]", ((c["Fz"], None, "C0"),)),
              ("upper-neck My (flexion +) [N m]", ((c["My"], None, "C0"),))]
    for ax, (title, curves) in zip(axes.flat, simple, strict=False):
        for values, label, color in curves:
            ax.plot(t, values, lw=1.2, color=color, label=label)
        ax.axhline(0.0, color="0.7", lw=0.6)
        frame.decorate(ax, xlabel=False)
        fit_y(ax, [values for values, _, _ in curves], [values[w] for values, _, _ in curves])
        ax.set_title(title, fontsize=9)
    before = "" if until is None else ", before the horizon"
    ax = axes.flat[6]
    for mode, color in zip(("NTE", "NTF", "NCE", "NCF"), ("C3", "C4", "C5", "C6"), strict=True):
        ax.plot(t, np.where(n.modes == mode, n.values, np.nan), lw=1.2, color=color, label=mode)
    ax.axhline(1.0, color="0.45", lw=0.8, ls="--", label="Nij = 1")
    nij_info = info["nij"]
    ax.plot([nij_info["time_s"] * 1e3], [nij_info["value"]], "ko", ms=4, label="reported max")
    frame.decorate(ax, xlabel=False)
    fit_y(ax, [n.values, np.array([0.0])], [n.values[w], np.array([0.0])])
    ax.set_title(f"Nij (FMVSS 208 intercepts, Hybrid III 50th male)\nmax {nij_info['value']:.3f} "
                 f"({nij_info['mode']}) at {nij_info['time_s'] * 1e3:.1f} ms{before}", fontsize=9)
    ax = axes.flat[7]
    nic_info = info["nic"]
    if c["t"].size > 1:
        _, _, curve = nic(c["t"], c["T1_ax_local"], c["OC_ax_local"], coefficient=settings["coefficient_m"],
                          window=settings["window_ms"] * 1e-3)
        ax.plot(t, curve, lw=1.2, color="C9", label="NIC(t)")
        results_end = float(c["t"][w][-1]) * 1e3
        ax.axvspan(t[0], min(t[0] + settings["window_ms"], results_end), color="0.92",
                   label=f"NIC's max taken here: its first {settings['window_ms']:g} ms"
                         + ("" if until is None else ", cut at the horizon"))
        if nic_info["max_m2_s2"] is not None:
            ax.plot([nic_info["time_s"] * 1e3], [nic_info["max_m2_s2"]], "ko", ms=4, label="reported max")
        frame.decorate(ax, xlabel=False)
        fit_y(ax, [curve], [curve[w]])
    shown = "none" if nic_info["max_m2_s2"] is None else f"{nic_info['max_m2_s2']:.3g}"
    ax.set_title(f"NIC [m^2/s^2] ({nic_info['impact_direction']} pulse; reported, not judged)\nmax {shown}"
                 + ("" if nic_info["time_s"] is None else f" at {nic_info['time_s'] * 1e3:.1f} ms") + before,
                 fontsize=9)
    for ax in axes[-1]:
        ax.set_xlabel("t [ms]")
    _figure_legend(fig, axes.flat, ncol=5)
    fig.savefig(path, dpi=110)
    return fig


def margins_figure(info: dict, path: Path) -> Figure:
    """Per level: each ligament element's peak force beside the failure force of its level, with the margin; the
    discs' peak forces (no verified failure data); the peaks those of the summary ``info`` (before the horizon)."""
    margins = info["element_margins"]["levels"]
    names = list(margins)
    until = horizon(info["validity"])
    fig = Figure(figsize=(12, 8), layout="constrained")
    fig.suptitle(f"{run_title(info)}: peak forces "
                 + ("over the whole run" if until is None else f"before the validity horizon ({until * 1e3:.1f} ms)")
                 + "; margin = failure force / peak force", fontsize=10)
    shown = [g for g in FAILURE_GROUPS if any(g in margins[level] for level in names)]
    axes = fig.subplots(2, 2 if len(shown) < 4 else 3)
    x = np.arange(len(names))
    for ax in axes.flat[len(shown) + 1:]:
        ax.set_visible(False)
    for ax, element in zip(axes.flat, shown, strict=False):
        entries = [margins[level].get(element) for level in names]
        peak = [e["peak_N"] if e else np.nan for e in entries]
        fail = [e["failure_N"] if e else np.nan for e in entries]
        ax.bar(x - 0.2, peak, 0.4, color="C0", label="peak force (model)")
        ax.bar(x + 0.2, fail, 0.4, color="0.6", label="failure force (Mattucci, mean)")
        for k, e in enumerate(entries):
            if e and e["margin"] is not None:
                ax.annotate(f"{e['margin']:.2f}", (x[k], max(peak[k], fail[k])), ha="center", va="bottom",
                            fontsize=7)
        ax.set_xticks(x, names, fontsize=8)
        ax.set_ylabel("force [N]")
        ax.set_title(element.replace("_", " "), fontsize=9)
    ax = axes.flat[len(shown)]
    for j, element in enumerate(("disc_anterior", "disc_posterior")):
        ax.bar(x + (j - 0.5) * 0.4, [margins[level].get(element, {}).get("peak_N", np.nan) for level in names], 0.4,
               color=f"C{j + 2}", label=element.replace("_", " "))
    ax.set_xticks(x, names, fontsize=8)
    ax.set_ylabel("peak force [N]")
    ax.set_title("discs: peak force (no verified failure data, no margin)", fontsize=9)
    _figure_legend(fig, [axes.flat[0], ax])
    fig.savefig(path, dpi=110)
    return fig


def levels_figure(c: dict[str, np.ndarray], info: dict, path: Path) -> Figure:
    """Per level: the peak rotation before the horizon (``info``), the levels' histories and, on its own panel,
    the C0–C2 hinge's (its range dwarfs theirs); the time after the horizon shaded."""
    names = list(info["level_rotation_peak_deg"])
    frame = _Frame.of(c["t"], info)
    until = frame.until
    fig = Figure(figsize=(14, 4.6), layout="constrained")
    fig.suptitle(f"{run_title(info)}: rotation of each level", fontsize=11)
    left, middle, right = fig.subplots(1, 3)
    t = c["t"] * 1e3
    w = slice(rows_before(c["t"], until))  # the rows before the horizon
    before = "" if until is None else f"\nbefore the validity horizon ({until * 1e3:.1f} ms)"
    left.bar(range(len(names)), list(info["level_rotation_peak_deg"].values()))
    left.set_xticks(range(len(names)), names, fontsize=8)
    left.set_ylabel("peak |rotation| [deg]")
    left.set_title("per-level peak rotation from home" + before, fontsize=9)
    for k, name in enumerate(names, 1):
        middle.plot(t, c[f"L{k}.rot_deg"], label=name)
    frame.decorate(middle)
    fit_y(middle, [c[f"L{k}.rot_deg"] for k in range(1, len(names) + 1)],
          [c[f"L{k}.rot_deg"][w] for k in range(1, len(names) + 1)])
    middle.set_title("lower-neck levels: rotation from home [deg]", fontsize=9)
    middle.set_ylabel("rotation [deg]")
    c0c2 = c["c0c2_rot_deg"] - c["c0c2_rot_deg"][0]
    right.plot(t, c0c2, "k--", label="C0-C2")
    frame.decorate(right)
    fit_y(right, [c0c2], [c0c2[w]])
    right.set_title("C0-C2 hinge: rotation from its start [deg]", fontsize=9)
    right.set_ylabel("rotation [deg]")
    _figure_legend(fig, [middle, right], ncol=8)
    fig.savefig(path, dpi=110)
    return fig


def _forward(curve: np.ndarray) -> np.ndarray:
    """An ARCGen corridor (t, value) ordered from its start in time to its end (the package may give either)."""
    return curve if curve[0, 0] <= curve[-1, 0] else curve[::-1]


def _rating_text(window: dict | None, key: str) -> str:
    """A channel's overall rating in a window of the summary's ratings, for a table cell."""
    if window is None:
        return "-"
    value = window["channels"][key]["overall"]
    return "not rated" if value is None else f"{value:.3f}"


def _window_name(window: dict) -> str:
    flags = [f for f, on in (("truncated", window["truncated"]), ("NOT results", window["not_results"])) if on]
    return f"0-{window['window_s'][1] * 1e3:.1f} ms" + (f"\n({', '.join(flags)})" if flags else "")


def volunteers_figure(c: dict[str, np.ndarray], volunteers: Volunteers, info: dict, path: Path) -> Figure:
    """Every rated channel (:data:`mjjoint.impact.volunteers.CHANNELS`) of the run against ``volunteers``: their
    ARCGen corridor (the band between the inner and outer corridors) and characteristic average over their whole
    test, the model over the whole run (past the horizon shaded), and the ISO/TS 18571 ratings of the summary
    ``info`` (``volunteers.ratings``) in a table, each window named with its span and whether it is truncated or
    past the horizon."""
    fig = Figure(figsize=(17, 8.5), layout="constrained")
    fig.suptitle(f"{run_title(info)}: against {volunteers.name} (ARCGen corridors, ISO/TS 18571 ratings)",
                 fontsize=11)
    axes = fig.subplots(2, 4)
    frame = _Frame.of(c["t"], info, {"t": np.array([volunteers.end_s])})
    w = slice(rows_before(c["t"], frame.until))
    ratings = info.get("volunteers", {}).get("ratings")
    rated = isinstance(ratings, dict)
    for ax, channel in zip(axes.flat, CHANNELS, strict=False):
        corridor = volunteers.corridors[channel.key]
        band = np.vstack([_forward(corridor.inner), _forward(corridor.outer)[::-1]])  # the closed envelope
        ax.fill(band[:, 0] * 1e3, band[:, 1], color="0.85", lw=0, label="volunteers: ARCGen corridor (1 SD)")
        ax.plot(corridor.average[:, 0] * 1e3, corridor.average[:, 1], color="0.35", lw=1, ls="--",
                label="volunteers: ARCGen characteristic average")
        values = channel.model(c)
        ax.plot(c["t"] * 1e3, values, color="C0", lw=1.4, label="model")
        frame.decorate(ax, xlabel=True)
        fit_y(ax, [values, band[:, 1]], [values[w], band[:, 1]])
        rating = ""
        if rated:
            rating = f"\nISO 18571: {_rating_text(ratings['results'], channel.key)} (results)"
            if ratings["whole_test"] is not None:
                end = ratings["whole_test"]["window_s"][1] * 1e3
                rating += f", {_rating_text(ratings['whole_test'], channel.key)} (to {end:.1f} ms, NOT results)"
        ax.set_title(f"{channel.label} [{channel.unit}]{rating}", fontsize=8)
    ax = axes.flat[-1]
    ax.axis("off")
    if rated:
        windows = [ratings["results"]] + ([ratings["whole_test"]] if ratings["whole_test"] is not None else [])
        rows = [[channel.key, *(_rating_text(win, channel.key) for win in windows)] for channel in CHANNELS]
        rows.append(["overall (mean)", *("-" if win["overall"] is None else f"{win['overall']:.3f}"
                                         for win in windows)])
        table = ax.table(cellText=rows, colLabels=["channel", *(_window_name(win) for win in windows)],
                         loc="upper center", cellLoc="center",
                         colWidths=[0.36, *([0.64 / len(windows)] * len(windows))])
        table.auto_set_font_size(False)
        table.set_fontsize(7)
        table.scale(1.0, 1.4)
        for (row, _), cell in table.get_celld().items():
            if row == 0:
                cell.set_height(cell.get_height() * 2)  # the windows' names take two lines
        ax.set_title("ISO/TS 18571 overall ratings per window", fontsize=8)
    else:
        ax.text(0.0, 1.0, textwrap.fill(str(ratings or "ratings not computed"), 50), transform=ax.transAxes,
                va="top", fontsize=8)
    _figure_legend(fig, axes.flat)
    fig.savefig(path, dpi=110)
    return fig
