"""One ARCGen call for every corridor the project ships (the NBDL volunteers' channels, Mattucci's ligament curves).

ARCGen (Hartlen D.C., Cronin D.S. (2022), Front. Bioeng. Biotechnol. 10:843148) re-parametrizes every curve by its
arc length, registers the curves (signal registration with interior warping control points) and takes, at each
normalized arc length, the mean point (the characteristic average) and the extent of its standard-deviation ellipse
(the inner and outer corridors). It is the package ``arcgen-python`` (its function ``arcgen.arcgen``; GPL-3.0, the
extra ``mjjoint[ratings]``), called with every setting stated (:data:`ARCGEN_SETTINGS`: the package's defaults of its
2024 and later releases, given explicitly so that every release computes the same). The corridors do not reach a
point every curve shares (the origin of a sled pulse or of a ligament pull): its spread is too small for the
corridor extraction, as the package's documentation says; they are not extended here.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["ARCGEN_SETTINGS", "arcgen_corridor", "settings_text"]

ARCGEN_SETTINGS = {"nResamplePoints": 250, "CorridorRes": 250, "NormalizeSignals": "on", "EllipseKFact": 1.0,
                   "MinCorridorWidth": 0.0, "nWarpCtrlPts": 2, "WarpingPenalty": 1e-2}
"""The settings passed to ``arcgen.arcgen`` (the package's names): 250 resampling points and a 250 × 250 corridor
grid, both axes normalized, corridors at 1 SD (EllipseKFact 1), no minimum width, 2 warping control points with
penalty 0.01."""


def settings_text() -> str:
    """:data:`ARCGEN_SETTINGS` as one line, for the header of a corridor file."""
    return ", ".join(f"{k}={v}" for k, v in ARCGEN_SETTINGS.items())


def arcgen_corridor(curves: Sequence[tuple[str, np.ndarray, np.ndarray]]
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The ARCGen characteristic average and the inner and outer corridors of ``curves`` (``(label, x, y)`` each, its
    own abscissae), each an array of :data:`ARCGEN_SETTINGS`'s ``nResamplePoints`` points ``(x, y)``."""
    from arcgen import arcgen  # the extra "ratings"

    signals = [{"data": np.column_stack([x, y]), "specId": label} for label, x, y in curves]
    with np.errstate(divide="ignore", invalid="ignore"):  # the package divides by the zero spread at the origin
        average, inner, outer, _, _ = arcgen(signals, Diagnostics="off", resultsToFile=False, **ARCGEN_SETTINGS)
    return np.asarray(average), np.asarray(inner), np.asarray(outer)
