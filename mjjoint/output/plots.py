"""Figures of result histories (matplotlib's Agg canvas; no display, no pyplot state).

Every figure is built by one helper, :func:`plot_vs_time`: panels of "quantity vs time",
each with several labelled series. The series of one figure keep their line style
across its panels (solid, dashed, dotted, dash-dot, in that order), so that curves
which lie on top of each other stay visible; a caller that shows the same cases in
several figures passes each case's style instead (``styles``), so that a case looks the
same in all of them. Where cases differ by less than a line width, ``difference_from``
puts below each panel one of every case's difference from a baseline case.
:func:`plot_run` adds ``deviation.png``: engine minus reference of each compared
quantity, normalised as in the comparison table, against its bound. The inputs are result-column dicts
(MODEL.md §11 names, as the engine and the reference write them) in one unit system:
``lb-in-s`` (lengths in in, forces in lb) or ``N-m-s`` (lengths plotted in mm, forces
in N). Time is plotted in ms.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from mjjoint.units import SI, US

__all__ = ["Panel", "Series", "contact_figure", "deviation_figure", "deviation_scale", "forces_figure",
           "loads_figure", "plot_run", "plot_vs_time", "rotation_figure"]

#: Line styles of the 1st, 2nd, … series of a figure (thick solid under thinner broken lines).
STYLES = (dict(color="C0", linestyle="-", linewidth=2.6, alpha=0.85),
          dict(color="C3", linestyle="--", linewidth=1.6),
          dict(color="C2", linestyle=":", linewidth=2.2),
          dict(color="0.45", linestyle="-.", linewidth=1.4),
          dict(color="C4", linestyle=(0, (5, 1, 1, 1)), linewidth=1.4))

#: Resolution of the PNGs; the figure is laid out at it (a layout at another dpi can clip the y labels).
DPI = 110

#: Names of the paper's elements (MODEL.md §1), used in panel titles where the id is one of them.
PAPER_ELEMENTS = {3: "anterior disc", 4: "posterior disc", 5: "A.L.L.", 6: "P.L.L.", 7: "posterior arch"}


@dataclass(frozen=True)
class _Units:
    length: str
    length_scale: float
    force: str
    moment: str


UNITS = {US: _Units("in", 1.0, "lb", "in·lb"), SI: _Units("mm", 1e3, "N", "N·m")}


#: Compared quantities of :mod:`mjjoint.check.compare` besides the element forces, with their panel titles.
COMPARED = {"gamma": "γ (rotation)", "x23": "x23 (T1 facet frame)", "x32": "x32 (C7 frame)",
            "F8": "F8 (facet contact)"}

Style = Mapping[str, object]


@dataclass(frozen=True)
class Series:
    """One labelled curve: ``values`` against ``t_ms``, in ``style`` (matplotlib line keywords) if given."""

    label: str
    t_ms: np.ndarray
    values: np.ndarray
    style: Style | None = None


@dataclass(frozen=True)
class Panel:
    """One axes: a title, a y-axis label (with its unit), its series and horizontal lines.

    ``hlines`` are ``(value, label)`` pairs drawn as thin horizontal lines (e.g. a bound).
    """

    title: str
    ylabel: str
    series: Sequence[Series]
    hlines: Sequence[tuple[float, str]] = ()


def plot_vs_time(path, title: str, panels: Sequence[Panel], *, ncols: int = 1,
                 marks_ms: Sequence[float] = ()) -> Path:
    """Write a PNG of panels of quantities against time.

    Parameters
    ----------
    path : str or Path
        The PNG to write (its folder is created).
    title : str
        Figure title (names the case).
    panels : sequence of Panel
        One axes each, filled row by row; a series' style follows its position in its panel.
    ncols : int
        Panels per row.
    marks_ms : sequence of float
        Times at which a thin vertical line is drawn on every panel.

    Returns
    -------
    Path
    """
    path = Path(path)
    nrows = -(-len(panels) // ncols)
    legend_rows = len(panels[0].series) if ncols == 1 else 1
    fig = Figure(figsize=(5.2 * ncols, 3.0 * nrows + 0.7 + 0.2 * legend_rows), layout="constrained", dpi=DPI)
    fig.suptitle(title, fontsize=11)
    axes = fig.subplots(nrows, ncols, squeeze=False, sharex=True).ravel()
    for ax, panel in zip(axes, panels, strict=False):
        for style, s in zip(STYLES, panel.series, strict=False):
            ax.plot(s.t_ms, s.values, label=s.label, **(style if s.style is None else s.style))
        for value, label in panel.hlines:
            ax.axhline(value, color="C3", linewidth=0.9, linestyle=(0, (4, 2)), label=label)
        for t in marks_ms:
            ax.axvline(t, color="0.6", linewidth=0.8, linestyle=":")
            ax.annotate(f" {t:g} ms", xy=(t, 0.98), xycoords=("data", "axes fraction"), va="top", fontsize=7,
                        color="0.4")
        ax.set_title(panel.title, fontsize=10)
        ax.set_ylabel(panel.ylabel)
        ax.grid(True, alpha=0.3)
        ax.ticklabel_format(axis="y", style="sci", scilimits=(-3, 4), useOffset=False)
    for ax in axes[len(panels):]:
        ax.set_visible(False)
    for ax in axes[max(len(panels) - ncols, 0):len(panels)]:
        ax.xaxis.set_tick_params(labelbottom=True)
        ax.set_xlabel("time [ms]")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncols=1 if legend_rows > 1 else len(labels), fontsize=8,
               frameon=False)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    return path


def _panels(cases: Mapping[str, Mapping[str, np.ndarray]],
            quantities: Sequence[tuple[str, str, str, float]], *, styles: Mapping[str, Style] | None = None,
            difference_from: str | None = None) -> list[Panel]:
    """A panel per ``(column, title, ylabel, scale)``, with a series per case that has the column.

    ``styles`` maps a case label to its line style. With ``difference_from`` (a case label),
    each panel is followed by one of every other case minus that case (interpolated onto
    its times), in the cases' styles.
    """
    styles = styles or {}
    panels = []
    for column, title, ylabel, scale in quantities:
        series = [Series(label, 1e3 * np.asarray(cols["t"]), scale * np.asarray(cols[column]), styles.get(label))
                  for label, cols in cases.items() if column in cols]
        panels.append(Panel(title, ylabel, series))
        if difference_from is not None:
            base = next(s for s in series if s.label == difference_from)
            panels.append(Panel(f"Δ{ylabel.split(' [')[0]}: difference from {difference_from}", f"Δ{ylabel}",
                                [Series(s.label, base.t_ms, np.interp(base.t_ms, s.t_ms, s.values) - base.values,
                                        s.style) for s in series if s is not base]))
    return panels


def rotation_figure(cases: Mapping[str, Mapping[str, np.ndarray]], path, *, title: str,
                    marks_ms: Sequence[float] = (), styles: Mapping[str, Style] | None = None,
                    difference_from: str | None = None) -> Path:
    """γ in degrees against time, one series per case (Figs 5.2, 5.5).

    Parameters
    ----------
    cases : mapping of label to result columns
        Each needs ``t`` and ``gamma_deg``.
    path : str or Path
    title : str
    marks_ms : sequence of float
        Times to mark with vertical lines.
    styles : mapping of label to line style, optional
        Each case's style (default: by position, :data:`STYLES`).
    difference_from : str, optional
        A case label: adds a lower panel of each other case's difference from it.
    """
    panels = _panels(cases, [("gamma_deg", "rotation of C7 relative to T1 (flexion +)", "γ [deg]", 1.0)],
                     styles=styles, difference_from=difference_from)
    return plot_vs_time(path, title, panels, marks_ms=marks_ms)


def contact_figure(cases: Mapping[str, Mapping[str, np.ndarray]], path, *, units: str, title: str,
                   styles: Mapping[str, Style] | None = None, difference_from: str | None = None) -> Path:
    """Contact-point coordinates x23, y23 (T1 facet frame) and x32, y32 (C7 frame) against time
    (Figs 5.3, 5.4, 5.6).

    ``styles`` and ``difference_from`` as for :func:`rotation_figure`; the difference
    panels lie below the panels of their coordinates.
    """
    u = UNITS[units]
    quantities = [(c, f"{c} ({frame} frame)", f"{c} [{u.length}]", u.length_scale)
                  for c, frame in (("x23", "T1 facet"), ("y23", "T1 facet"), ("x32", "C7"), ("y32", "C7"))]
    panels = _panels(cases, quantities, styles=styles, difference_from=difference_from)
    if difference_from is not None:  # rows: x23 y23 / Δx23 Δy23 / x32 y32 / Δx32 Δy32
        panels = [panels[k] for k in (0, 2, 1, 3, 4, 6, 5, 7)]
    return plot_vs_time(path, title, panels, ncols=2)


def forces_figure(cases: Mapping[str, Mapping[str, np.ndarray]], path, *, element_ids: Sequence[int],
                  units: str, title: str) -> Path:
    """Each element force against time, along the element's line (``f{j}_axial``: tension +, compression −;
    :mod:`mjjoint.model.element_forces`) where every case has it, else its magnitude ``f{j}_mag``; and the
    facet contact force F8."""
    u = UNITS[units]
    axial = all(f"f{j}_axial" in cols for cols in cases.values() for j in element_ids)
    quantities = [(f"f{j}_axial" if axial else f"f{j}_mag",
                   f"element {j}" + (f": {PAPER_ELEMENTS[j]}" if j in PAPER_ELEMENTS else ""),
                   f"f{j} along its line [{u.force}], tension +" if axial else f"|f{j}| [{u.force}]", 1.0)
                  for j in element_ids]
    quantities.append(("F8", "facet contact force", f"F8 [{u.force}]", 1.0))
    return plot_vs_time(path, title, _panels(cases, quantities), ncols=2)


def loads_figure(columns: Mapping[str, np.ndarray], path, *, units: str, title: str) -> Path:
    """The applied load history F(1,3), F(2,3) and M3 against time (Fig. 5.1)."""
    u = UNITS[units]
    t_ms = 1e3 * np.asarray(columns["t"])
    panels = [Panel("forces on C7 at the load point (x2, y2 components)", f"force [{u.force}]",
                    [Series("F(1,3), + posterior", t_ms, np.asarray(columns["F13"])),
                     Series("F(2,3), + superior", t_ms, np.asarray(columns["F23"]))]),
              Panel("couple on C7 (+ flexion)", f"M3 [{u.moment}]", [Series("M3", t_ms, np.asarray(columns["M3"]))])]
    return plot_vs_time(path, title, panels)


def deviation_scale(reference: np.ndarray) -> float:
    """The normaliser of :func:`mjjoint.check.compare.deviation`: the range of ``reference``; where the
    range is below 1e-3 of ``max |reference|``, that maximum; where both are zero, 1 (absolute)."""
    r = np.asarray(reference, dtype=float)
    peak = float(np.max(np.abs(r))) if r.size else 0.0
    span = float(r.max() - r.min()) if r.size else 0.0
    if span >= 1e-3 * peak and span > 0.0:
        return span
    return peak if peak > 0.0 else 1.0


def deviation_figure(engine: Mapping[str, np.ndarray], reference: Mapping[str, np.ndarray], path, *,
                     element_ids: Sequence[int], title: str, bounds: Mapping[str, float | None] | None = None
                     ) -> Path:
    """Engine minus reference of each compared quantity against time, normalised (DESIGN.md §5).

    Each panel shows ``(q_e − q_r) / s`` with ``s`` the :func:`deviation_scale` of the
    reference, so that its largest magnitude is the ``max_rel`` of the comparison table,
    and ``±bound`` where ``bounds`` gives the quantity one.

    Parameters
    ----------
    engine, reference : mapping of column name to array
        Result columns (``t``, ``gamma``, ``x23``, ``x32``, ``F8``, ``f{j}_mag``).
    path : str or Path
    element_ids : sequence of int
        Element ids j of the ``f{j}_mag`` panels.
    title : str
    bounds : mapping of quantity name to bound, optional
        As in the comparison's quantities (``None``: no bound).
    """
    bounds = bounds or {}
    names = {**COMPARED, **{f"f{j}_mag": f"|f{j}|" + (f" ({PAPER_ELEMENTS[j]})" if j in PAPER_ELEMENTS else "")
                            for j in element_ids}}
    t_ms = 1e3 * np.asarray(engine["t"])
    panels = []
    for name, label in names.items():
        if name not in engine or name not in reference:
            continue
        e, r = np.asarray(engine[name], dtype=float), np.asarray(reference[name], dtype=float)
        n = min(len(e), len(r))
        rel = (e[:n] - r[:n]) / deviation_scale(r[:n])
        bound = bounds.get(name)
        worst = float(np.max(np.abs(rel))) if n else float("nan")
        verdict = "" if bound is None else (" ≤ " if worst <= bound else " > BOUND ") + f"{bound:g}"
        # A bound far above the deviation would flatten the curve: draw it only within 20x of the data.
        shown = bound is not None and bound <= 20.0 * max(worst, 1e-300)
        panels.append(Panel(f"{label}: max {worst:.3g}{verdict}", "relative deviation",
                            [Series("engine − reference, over the reference's range (max |ref| where flat)",
                                    t_ms[:n], rel)],
                            [(bound, "± bound"), (-bound, "_nolegend_")] if shown else []))
    return plot_vs_time(path, title, panels, ncols=2)


def plot_run(engine: Mapping[str, np.ndarray] | None, reference: Mapping[str, np.ndarray] | None, out_dir, *,
             element_ids: list[int], units: str, label: str = "",
             bounds: Mapping[str, float | None] | None = None) -> list[Path]:
    """Write ``rotation.png``, ``contact.png`` and ``forces.png`` of one run, engine and reference overlaid,
    and, with both, ``deviation.png`` (:func:`deviation_figure`).

    Parameters
    ----------
    engine, reference : mapping of column name to array, or None
        Result columns in ``units``; a None one is left out.
    out_dir : str or Path
    element_ids : list of int
        Element ids j whose ``f{j}_mag`` is plotted.
    units : {"lb-in-s", "N-m-s"}
    label : str
        Names the case in the figure titles.
    bounds : mapping of quantity name to bound, optional
        The comparison's bound per quantity (e.g. ``{name: q["bound"] for name, q in
        comparison.quantities.items()}``), drawn on ``deviation.png``.

    Returns
    -------
    list of Path
        The figures written.
    """
    cases = {name: cols for name, cols in (("engine", engine), ("reference", reference)) if cols is not None}
    if not cases:
        raise ValueError("plot_run needs the engine's or the reference's columns")
    out_dir = Path(out_dir)
    suffix = f": {label}" if label else ""
    written = [rotation_figure(cases, out_dir / "rotation.png", title=f"Angle of rotation{suffix}"),
               contact_figure(cases, out_dir / "contact.png", units=units,
                              title=f"Contact-point coordinates{suffix}"),
               forces_figure(cases, out_dir / "forces.png", element_ids=element_ids, units=units,
                             title=f"Element forces{suffix}")]
    if engine is not None and reference is not None:
        written.append(deviation_figure(engine, reference, out_dir / "deviation.png", element_ids=element_ids,
                                        title=f"Engine − reference, normalised as in the comparison{suffix}",
                                        bounds=bounds))
    return written
