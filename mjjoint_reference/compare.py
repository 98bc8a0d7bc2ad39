"""Deviation between two result tables, normalised as DESIGN.md §5 prescribes."""

from __future__ import annotations

import numpy as np

#: Columns that are bookkeeping rather than results.
NOT_RESULTS = frozenset({"t", "F13", "F23", "M3", "iterations", "residual_inf", "converged", "wall_s",
                         "damping_min_eig", "growth_rate", "amplification", "stable", "n_branch_viol",
                         "n_tested_viol", "facet_tension"})


def relative_deviation(test, ref) -> tuple[float, float]:
    """``(max_abs, max_rel)`` of ``test`` against ``ref`` over a history.

    The relative deviation divides by the range of ``ref`` (max − min); where the range
    is below 1e-3 of max |ref|, by max |ref|; where ``ref`` is all zero it equals the
    absolute deviation.
    """
    test, ref = np.asarray(test, dtype=float), np.asarray(ref, dtype=float)
    dev = float(np.max(np.abs(test - ref))) if ref.size else 0.0
    peak = float(np.max(np.abs(ref))) if ref.size else 0.0
    spread = float(np.ptp(ref)) if ref.size else 0.0
    if peak == 0.0:
        return dev, dev
    scale = spread if spread >= 1e-3 * peak else peak
    return dev, dev / scale


def compare_histories(a: dict, b: dict, columns=None) -> dict[str, tuple[float, float]]:
    """Per-column ``(max_abs, max_rel)`` of table ``a`` against reference table ``b``."""
    names = columns or [c for c in b if c in a and c not in NOT_RESULTS]
    n = min(len(a["t"]), len(b["t"]))
    return {c: relative_deviation(a[c][:n], b[c][:n]) for c in names}
