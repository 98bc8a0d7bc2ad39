"""Analysis of a sweep's results: response plots, local sensitivities, output distributions.

* **Response plots** ``response_OUTPUT.png``: each output against each swept parameter (one
  panel per parameter; the base case marked).
* **Local sensitivities** ``sensitivity.csv``: the normalised derivative
  ``S = (∂y/∂p) · p0 / y0`` of every output y to every numeric parameter p at the base case
  (p0, y0), by **finite differences of the sweep's own cases**: among the converged cases with
  every other parameter at its base value, the nearest value on each side of p0 gives a central
  difference (one-sided where only one side exists). ``[sensitivity] step`` in the description
  adds the base case and p0·(1 ± step) for exactly this purpose. Where p0 or y0 is zero the
  derivative is reported unnormalised (``normalised`` empty).
* **Distributions** ``distributions.png`` and ``summary.json`` (mean, standard deviation, 5 %,
  50 % and 95 % points of each output) for a Latin-hypercube (Monte Carlo) sweep.
"""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

from mjjoint.errors import InputError
from mjjoint.output.files import write_text_atomic
from mjjoint.sweep.outputs import output_unit
from mjjoint.sweep.run import METADATA_KEY
from mjjoint.units import UNIT_SYSTEMS, law_constant_units

__all__ = ["OUTPUT_WORDS", "output_label", "read_results", "sensitivities", "write_report"]


def read_results(path: str | Path) -> tuple[dict[str, list], dict]:
    """The columns of a results file and its sweep metadata (``description``, ``units``, ...).

    Raises
    ------
    InputError
        If there is no such file, ``path`` is a directory or the file is not a finished mjjoint sweep.
    """
    path = Path(path)
    allowed = "a Parquet file written by mjjoint sweep"
    if not path.is_file():
        raise InputError("RESULTS", allowed, "is a directory" if path.is_dir() else "no such file", source=str(path))
    try:
        table = pq.read_table(path)
    except (OSError, ValueError) as exc:
        raise InputError("RESULTS", allowed, str(exc), source=str(path)) from None
    meta = (table.schema.metadata or {}).get(METADATA_KEY)
    if meta is None:
        raise InputError("RESULTS", "a finished mjjoint sweep (metadata key mjjoint.sweep)",
                         "a Parquet file without it", source=str(path))
    return {name: table[name].to_pylist() for name in table.column_names}, json.loads(meta)


def _on_base_line(cols: dict, params: list[dict], name: str, row: int) -> bool:
    return all(cols[f"param.{q['name']}"][row] == q["base"] for q in params if q["name"] != name)


def sensitivities(cols: dict, meta: dict) -> list[dict]:
    """Normalised finite-difference sensitivities at the base case (module docstring).

    Returns
    -------
    list of dict
        ``parameter, output, p0, y0, derivative, normalised, method`` per numeric parameter and
        output with a base case and at least one neighbour.
    """
    params = meta["description"]["parameters"]
    outputs = meta["description"]["outputs"]["summary"]
    ok = [r for r, c in enumerate(cols["converged"]) if c]
    out = []
    for p in params:
        base = p["base"]
        if isinstance(base, bool) or not isinstance(base, (int, float)):
            continue
        line = [r for r in ok if _on_base_line(cols, params, p["name"], r)]
        values = {r: cols[f"param.{p['name']}"][r] for r in line}
        centre = [r for r in line if values[r] == base]
        if not centre:
            continue
        below = max((r for r in line if values[r] < base), key=lambda r: values[r], default=None)
        above = min((r for r in line if values[r] > base), key=lambda r: values[r], default=None)
        if below is None and above is None:
            continue
        lo, hi = (below if below is not None else centre[0]), (above if above is not None else centre[0])
        method = "central" if below is not None and above is not None else ("forward" if below is None
                                                                             else "backward")
        for name in outputs:
            y = cols[f"out.{name}"]
            y0 = y[centre[0]]
            if y0 is None or y[lo] is None or y[hi] is None:
                continue
            derivative = (y[hi] - y[lo]) / (values.get(hi, base) - values.get(lo, base))
            normalised = derivative * base / y0 if base != 0 and y0 != 0 else None
            out.append({"parameter": p["name"], "output": name, "p0": base, "y0": y0, "derivative": derivative,
                        "normalised": normalised, "method": method})
    return out


def _stats(values: list) -> dict:
    v = np.array([x for x in values if x is not None], dtype=float)
    if v.size == 0:
        return {"n": 0}
    p5, p50, p95 = np.percentile(v, [5, 50, 95])
    return {"n": int(v.size), "mean": float(v.mean()), "sd": float(v.std(ddof=1)) if v.size > 1 else 0.0,
            "p5": float(p5), "p50": float(p50), "p95": float(p95)}


def _positions(values: list) -> tuple[np.ndarray, list | None]:
    """Plot positions of a parameter's values; labels for flags and named values."""
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        return np.array(values, dtype=float), None
    def text(v) -> str:
        return ("on" if v else "off") if isinstance(v, bool) else str(v)

    labels = sorted({text(v) for v in values})
    return np.array([labels.index(text(v)) for v in values], dtype=float), labels


OUTPUT_WORDS = {
    "peak_gamma_deg": "peak rotation γ of C7 (flexion +)",
    "final_gamma_deg": "final rotation γ of C7 (flexion +)",
    "delta_x23": "contact's travel on the T1 facet, Δx23",
    "delta_x32": "contact's travel on the C7 facet, Δx32",
    "peak_F8": "largest facet force F8",
    "min_F8": "smallest facet force F8 (< 0: pulls)",
    "peak_disc_force": "peak disc force",
    "peak_ligament_force": "peak ligament force",
    "min_ligament_margin": "least ligament margin to its law's branch end",
    "max_branch_viol": "most law channels off their rising branch",
}
"""Each summary output in words, for axis labels (:data:`mjjoint.sweep.outputs.OUTPUTS`)."""


def output_label(name: str, units: str) -> str:
    """An output's axis label: its words and unit."""
    return f"{OUTPUT_WORDS.get(name, name.replace('_', ' '))} [{output_unit(name, units)}]"


def _parameter_label(p: dict, units: str) -> str:
    """A parameter's axis label in words, with its unit where it has a known one."""
    from mjjoint.output.labels import element_words

    path = str(p.get("path") or "")
    if p.get("op") == "facet_angle" or path.endswith("alpha_deg"):
        return "facet angle α [deg]"
    if p.get("op") == "load_scale":
        return "load scale [× the loads' departure from row 0]"
    if p.get("op") == "table_4_1_constants":
        return "ligament constants (Table 4.1 tests, A.L.L./P.L.L.)"
    if path == "velocity.enabled":
        return "velocity term"
    if path.endswith("]") and ".constants[" in path:
        k = int(path.rsplit("[", 1)[1][:-1])
        names = law_constant_units("x_xdot", units) if units in UNIT_SYSTEMS else None
        element = path.split(".constants[")[0].removeprefix("elements")
        where = element_words(element.lstrip(".")) if element.startswith(".") else f"element {element.strip('[]')}"
        if names is not None and 0 <= k < 5:
            return f"{where}: A{k + 1} [{names[k]}]"
    return str(p["name"]).replace("_", " ")


#: At most this many distinct values of the colouring parameter get a legend entry each; more get a colour bar.
LEGEND_VALUES = 8


def _colour_by(cols: dict, params: list[dict], p: dict, ok: list[int]) -> dict | None:
    """The other parameter that colours the panel of ``p``: the first that varies among the cases ``ok``."""
    for q in params:
        if q is not p and len({str(cols[f"param.{q['name']}"][r]) for r in ok}) > 1:
            return q
    return None


def _response_panel(ax, cols: dict, params: list[dict], p: dict, ok: list[int], y: np.ndarray, units: str) -> None:
    """One output against ``p``: the cases coloured by another swept parameter, those that differ in ``p`` alone
    joined by a line; the base case marked."""
    import matplotlib

    x, labels = _positions([cols[f"param.{p['name']}"][r] for r in ok])
    q = _colour_by(cols, params, p, ok)
    others = [o for o in params if o is not p]
    lines: dict[tuple, list[int]] = {}
    for i, r in enumerate(ok):
        lines.setdefault(tuple(str(cols[f"param.{o['name']}"][r]) for o in others), []).append(i)
    if q is None:
        ax.plot(x, y, "o", ms=3.5, color="C0", label="cases")
    else:
        values = [cols[f"param.{q['name']}"][r] for r in ok]
        shades, names = _positions(values)
        distinct = sorted(set(shades))
        cmap = matplotlib.colormaps["viridis"]
        span = max(distinct) - min(distinct) or 1.0
        colour = [cmap((v - min(distinct)) / span) for v in shades]
        for members in lines.values():
            if len(members) > 1:
                order = sorted(members, key=lambda i: x[i])
                ax.plot(x[order], y[order], "-", lw=0.8, color=colour[order[0]], alpha=0.6)
        ax.scatter(x, y, c=[colour[i] for i in range(len(ok))], s=14, zorder=3)
        title = _parameter_label(q, units)
        if len(distinct) <= LEGEND_VALUES:
            for v in distinct:
                i = int(np.flatnonzero(shades == v)[0])
                text = names[int(v)] if names is not None else f"{values[i]:g}"
                ax.plot([], [], "o", ms=4, color=colour[i], label=text)
        else:
            mappable = matplotlib.cm.ScalarMappable(matplotlib.colors.Normalize(min(distinct), max(distinct)), cmap)
            ax.figure.colorbar(mappable, ax=ax).set_label(f"colour: {title}", fontsize=7)
    base = [i for i, r in enumerate(ok) if cols["role"][r] == "base"]
    if base:
        ax.plot(x[base], y[base], "s", mfc="none", mec="C3", ms=8, mew=1.5, label="base case", zorder=4)
    if q is None or len(set(_positions([cols[f"param.{q['name']}"][r] for r in ok])[0])) <= LEGEND_VALUES:
        ax.legend(fontsize=6, title=None if q is None else f"colour: {_parameter_label(q, units)}", title_fontsize=6)
    elif base:
        ax.legend(fontsize=6)
    if labels is not None:
        ax.set_xticks(range(len(labels)), labels, rotation=30, fontsize=7)
    ax.set_xlabel(_parameter_label(p, units), fontsize=8)
    ax.grid(alpha=0.3)


def _figures(cols: dict, meta: dict, out: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    desc = meta["description"]
    params, outputs = desc["parameters"], desc["outputs"]["summary"]
    ok = [r for r, c in enumerate(cols["converged"]) if c]
    written = []
    for name in outputs:
        fig, axes = plt.subplots(1, len(params), figsize=(4.2 * len(params), 3.6), squeeze=False,
                                 layout="constrained")
        y = np.array([cols[f"out.{name}"][r] for r in ok], dtype=float)
        for ax, p in zip(axes[0], params, strict=True):
            _response_panel(ax, cols, params, p, ok, y, meta["units"])
        axes[0][0].set_ylabel(output_label(name, meta["units"]), fontsize=8)
        fig.suptitle(f"sweep {desc['name']}: {OUTPUT_WORDS.get(name, name)} against each parameter "
                     f"({len(ok)} converged cases)", fontsize=10)
        path = out / f"response_{name}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    if desc["combine"]["rule"] == "latin_hypercube":
        fig, axes = plt.subplots(1, len(outputs), figsize=(3.0 * len(outputs), 2.8), squeeze=False,
                                 layout="constrained")
        for ax, name in zip(axes[0], outputs, strict=True):
            ax.hist([cols[f"out.{name}"][r] for r in ok if cols["role"][r] == "design"], bins=30,
                    label="design cases")
            ax.set_xlabel(output_label(name, meta["units"]), fontsize=8)
            ax.set_ylabel("cases", fontsize=8)
            ax.legend(fontsize=7)
        path = out / "distributions.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    return written


def write_report(results: str | Path, out: str | Path) -> tuple[list[Path], str]:
    """Write the report of ``results`` into the folder ``out``.

    Returns
    -------
    written : list of Path
    text : str
        The sensitivity table and the failure count, as printed by ``mjjoint sweep-report``.
    """
    import importlib.util

    cols, meta = read_results(results)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows = sensitivities(cols, meta)
    path = out / "sensitivity.csv"
    table = io.StringIO()
    writer = csv.DictWriter(table, ["parameter", "output", "p0", "y0", "derivative", "normalised", "method"])
    writer.writeheader()
    writer.writerows(rows)
    write_text_atomic(path, table.getvalue())
    written = [path]
    desc = meta["description"]
    design = [r for r, role in enumerate(cols["role"]) if role == "design"]
    summary = {"cases": len(cols["case_id"]), "failed": sum(not c for c in cols["converged"]),
               "units": meta["units"], "rule": desc["combine"]["rule"],
               "outputs": {name: _stats([cols[f"out.{name}"][r] for r in design])
                           for name in desc["outputs"]["summary"]}}
    path = out / "summary.json"
    write_text_atomic(path, json.dumps(summary, indent=1) + "\n")
    written.append(path)
    if importlib.util.find_spec("matplotlib") is not None:
        written += _figures(cols, meta, out)
    lines = [f"{desc['name']}: {summary['cases']} cases, {summary['failed']} failed, rule {summary['rule']}",
             "local sensitivities at the base case, S = (dy/dp) p0/y0, finite differences of the sweep's cases:"]
    if not rows:
        lines.append("  (none: no base case with a neighbour on a line of one numeric parameter)")
    for r in rows:
        s = "n/a" if r["normalised"] is None else f"{r['normalised']:+.4g}"
        lines.append(f"  {r['parameter']:>24s} -> {r['output']:<22s} S = {s:>10s}   ({r['method']}, "
                     f"dy/dp = {r['derivative']:.4g})")
    if importlib.util.find_spec("matplotlib") is None:
        lines.append("figures skipped: matplotlib is not installed (pip install 'mjjoint[figures]')")
    return written, "\n".join(lines)
