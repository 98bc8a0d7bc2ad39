"""Load–deflection figures of ligament tests: loops (Fig. 4.1, 3.11–3.16) and data vs fit (Fig. 4.2–4.5).

matplotlib (the ``figures`` extra) is imported on use, with the Agg backend, so the rest
of mjjoint does not need it.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from mjjoint.ligament.fit import FitReport, design_matrix
from mjjoint.ligament.records import Record

__all__ = ["plot_fit", "plot_loops"]


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _labels(ax, units: str) -> None:
    length, force = ("in", "lb") if units == "lb-in-s" else ("m", "N")
    ax.set_xlabel(f"deflection x [{length}]")
    ax.set_ylabel(f"load F [{force}]")
    ax.grid(alpha=0.3)


def plot_loops(records: Sequence[Record], path: str | Path, *, units: str = "lb-in-s",
               title: str = "Load vs. deflection") -> None:
    """One load–deflection loop per record on one set of axes, written as PNG."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    for r in records:
        ax.plot(r.x, r.F, lw=1.2, label=f"test {r.test}")
    _labels(ax, units)
    ax.set_title(title)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_fit(records: Sequence[Record], report: FitReport, path: str | Path, *,
             units: str = "lb-in-s") -> None:
    """Data and fitted Eq 2.1 per test (like Fig. 4.2–4.5), one panel per test, as PNG.

    Each panel shows the record (points), its own fit and the pooled fit on the same
    samples, and the pooled fit's static curve ``P(x, 0)``.
    """
    plt = _pyplot()
    n = len(records)
    cols = min(n, 2)
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(5.2 * cols, 4.0 * rows), squeeze=False)
    pooled = np.array(report.pooled.constants)
    for ax, r in zip(axes.flat, records, strict=False):
        v = report.velocities[r.test]
        fit = report.per_test[r.test]
        X = design_matrix(r.x, v, fit.form)
        ax.plot(r.x, r.F, ".", ms=2.5, color="0.4", label="data")
        ax.plot(r.x, X @ np.array(fit.constants), lw=1.3, label=f"fit, test {r.test} (R² {fit.r2:.4f})")
        if n > 1:
            ax.plot(r.x, X @ pooled, lw=1.0, ls="--", label="pooled fit")
        xs = np.linspace(float(r.x.min()), float(r.x.max()), 200)
        ax.plot(xs, design_matrix(xs, np.zeros_like(xs), fit.form) @ pooled, lw=0.8, ls=":", color="k",
                label="pooled static P(x, 0)")
        _labels(ax, units)
        ax.set_title(f"Load vs. deflection — test {r.test}")
        ax.legend(fontsize=7)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
