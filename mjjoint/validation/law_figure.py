"""The figure of the laws through failure against their ARCGen corridors (MODEL.md §18).

One panel per law that has a corridor of its own level (``failure_laws.json``, ``check.arcgen_corridor``): the
specimens' full curves, the ARCGen corridor (the region its closed boundary encloses) and characteristic average,
the law's intact force ``P(x, x)`` up to failure (solid) and its post-failure decay beyond (dashed), and its failure
point. ``python -m mjjoint.validation.law_figure PNG`` writes it (default ``docs/validation/ligament_laws/
laws_arcgen.png``). With ``--rate high_rate`` the same for the laws at the high-rate tests' strain rate (with their
rate factor; the A.L.L.'s and the capsules' have none) against the high-rate curves' corridors (``high_rate``: the
rate factor's prediction; default ``docs/validation/ligament_laws/laws_high_rate.png``).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Polygon

from mjjoint.law.failure import LAWS_FILE, FailureLaw
from mjjoint.output.plots import DPI
from mjjoint.resources import data_path
from mjjoint.validation.arc_corridor import HIGH_RATE, QUASI_STATIC, ligament_corridor
from mjjoint.validation.failure_laws import curves_by_group

__all__ = ["DEFAULT_PATH", "law_figure", "main"]

DEFAULT_PATH = {QUASI_STATIC: Path("docs/validation/ligament_laws/laws_arcgen.png"),
                HIGH_RATE: Path("docs/validation/ligament_laws/laws_high_rate.png")}
_TITLE = {QUASI_STATIC: "Ligament laws through failure (fitted) against the ARCGen 1 SD corridors of the curves they "
                        "were fitted on (Mattucci et al. 2012, quasi-static)",
          HIGH_RATE: "The laws at the high-rate tests' strain rate (the rate factor's prediction; none for the A.L.L. "
                     "and capsular) against the high-rate curves' ARCGen 1 SD corridors (Mattucci et al. 2012)"}


def _judged(entry: dict, rate: str) -> dict | None:
    """A ``failure_laws.json`` entry's corridor check at ``rate`` (None without a corridor)."""
    return entry["check"].get("arcgen_corridor") if rate == QUASI_STATIC else entry.get(HIGH_RATE)


def law_figure(path: Path, rate: str = QUASI_STATIC) -> Path:
    """Write the figure (module docstring) of the laws at ``rate`` to ``path``; returns it."""
    laws = json.loads(data_path(LAWS_FILE).read_text(encoding="utf-8"))["laws"]
    groups = curves_by_group(rate)
    panels = [(lig, lv, e) for lig in sorted(laws) for lv, e in sorted(laws[lig].items())
              if e["fitted_on"] == "level" and _judged(e, rate)]
    ncols = 4
    nrows = -(-len(panels) // ncols)
    fig = Figure(figsize=(4.2 * ncols, 3.0 * nrows + 0.8), layout="constrained", dpi=DPI)
    fig.suptitle(_TITLE[rate], fontsize=11)
    axes = fig.subplots(nrows, ncols, squeeze=False).ravel()
    for ax, (lig, lv, e) in zip(axes, panels, strict=False):
        law, arc = FailureLaw.from_fields(e), ligament_corridor(lig, lv, rate)
        judged = _judged(e, rate)
        strain_rate = judged.get("strain_rate_per_s", 0.0)
        ax.add_patch(Polygon(arc.boundary, closed=True, facecolor="C0", alpha=0.18, edgecolor="C0", linewidth=0.6,
                             label="ARCGen corridor (1 SD)"))
        for k, (_, x, f) in enumerate(groups[lig][lv]):
            ax.plot(x * 1e3, f, color="0.55", linewidth=0.7, label="specimens" if k == 0 else None)
        ax.plot(arc.average[:, 0], arc.average[:, 1], color="C0", linewidth=1.4, label="characteristic average")
        x = np.linspace(0.0, law.failure_deflection, 200)
        ax.plot(x * 1e3, law.force(x, x, strain_rate), color="C3", linewidth=2.2, label="law up to failure")
        post = np.linspace(law.failure_deflection, law.failure_deflection + 3.0 * law.decay, 100)
        ax.plot(post * 1e3, law.force(post, post, strain_rate), color="C3", linestyle="--", linewidth=1.2,
                label="law after failure")
        ax.plot(law.failure_deflection * 1e3, law.force(law.failure_deflection, 0.0, strain_rate), "o", color="C3",
                markersize=5, label="failure point")
        toe = f", k₀ {law.toe_stiffness * 1e-3:.1f} N/mm" if law.toe_stiffness > 0.0 else ""
        at = (f" at {strain_rate:g} /s" + ("" if law.rate_sensitivity > 0.0 else " (no rate factor)")
              if strain_rate else "")
        name = lig.replace("ligamentum_", "").replace("_", " ")
        ax.set_title(f"{name} {lv}{at}: {judged['inside']}/{judged['points']} inside{toe}", fontsize=9)
        ax.set_xlabel("deflection [mm]", fontsize=8)
        ax.set_ylabel("force [N]", fontsize=8)
        ax.grid(True, alpha=0.3)
        ax.tick_params(labelsize=7)
    for ax in axes[len(panels):]:
        ax.set_visible(False)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncols=len(labels), fontsize=8, frameon=False)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    return path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m mjjoint.validation.law_figure", description=__doc__.split("\n")[0])
    parser.add_argument("png", type=Path, nargs="?", help="the PNG (default: DEFAULT_PATH of the rate)")
    parser.add_argument("--rate", choices=tuple(DEFAULT_PATH), default=QUASI_STATIC,
                        help="the laws at this rate against its curves (default: quasi_static)")
    args = parser.parse_args(argv)
    print(f"wrote {law_figure(args.png or DEFAULT_PATH[args.rate], args.rate)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
