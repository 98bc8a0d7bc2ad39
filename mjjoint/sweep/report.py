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

__all__ = ["read_results", "sensitivities", "write_report"]


def read_results(path: str | Path) -> tuple[dict[str, list], dict]:
    """The columns of a results file and its sweep metadata (``description``, ``units``, ...).

    Raises
    ------
    InputError
        If the file is not a finished mjjoint sweep.
    """
    path = Path(path)
    try:
        table = pq.read_table(path)
    except (OSError, ValueError) as exc:
        raise InputError("RESULTS", "a Parquet file written by mjjoint sweep", f"{path}: {exc}") from None
    meta = (table.schema.metadata or {}).get(METADATA_KEY)
    if meta is None:
        raise InputError("RESULTS", "a finished mjjoint sweep (metadata key mjjoint.sweep)", str(path))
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
    labels = sorted({str(v) for v in values})
    return np.array([labels.index(str(v)) for v in values], dtype=float), labels


#: Units of Eq 2.1's A1..A5 per unit system (A5 of the x·ẋ forms).
_CONSTANT_UNITS = {"lb-in-s": ("lb", "lb/in", "lb/in²", "lb/in³", "lb·s/in²"),
                   "N-m-s": ("N", "N/m", "N/m²", "N/m³", "N·s/m²")}


def _parameter_label(p: dict, units: str) -> str:
    """A parameter's axis label with its unit where it has a known one."""
    if p.get("op") == "facet_angle" or str(p.get("path", "")).endswith("alpha_deg"):
        return f"{p['name']} [deg]"
    if p.get("op") == "load_scale":
        return f"{p['name']} [× the loads' departure from row 0]"
    path = str(p.get("path") or "")
    if path.endswith("]") and ".constants[" in path:
        k = int(path.rsplit("[", 1)[1][:-1])
        names = _CONSTANT_UNITS.get(units)
        if names is not None and 0 <= k < 5:
            return f"{p['name']} (A{k + 1}) [{names[k]}]"
    return str(p["name"])


def _figures(cols: dict, meta: dict, out: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    desc = meta["description"]
    params, outputs = desc["parameters"], desc["outputs"]["summary"]
    ok = [r for r, c in enumerate(cols["converged"]) if c]
    written = []
    for name in outputs:
        fig, axes = plt.subplots(1, len(params), figsize=(3.2 * len(params), 3.0), squeeze=False)
        y = np.array([cols[f"out.{name}"][r] for r in ok], dtype=float)
        for ax, p in zip(axes[0], params, strict=True):
            x, labels = _positions([cols[f"param.{p['name']}"][r] for r in ok])
            ax.plot(x, y, "o", ms=3, alpha=0.6, label="cases")
            base = [i for i, r in enumerate(ok) if cols["role"][r] == "base"]
            if base:
                ax.plot(x[base], y[base], "s", color="C3", ms=6, label="base case")
            if labels is not None:
                ax.set_xticks(range(len(labels)), labels, rotation=30, fontsize=7)
            ax.set_xlabel(_parameter_label(p, meta["units"]), fontsize=8)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
        axes[0][0].set_ylabel(f"{name} [{output_unit(name, meta['units'])}]")
        fig.suptitle(f"{desc['name']}: {name}", fontsize=10)
        fig.tight_layout()
        path = out / f"response_{name}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    if desc["combine"]["rule"] == "latin_hypercube":
        fig, axes = plt.subplots(1, len(outputs), figsize=(3.0 * len(outputs), 2.8), squeeze=False)
        for ax, name in zip(axes[0], outputs, strict=True):
            ax.hist([cols[f"out.{name}"][r] for r in ok if cols["role"][r] == "design"], bins=30,
                    label="design cases")
            ax.set_xlabel(f"{name} [{output_unit(name, meta['units'])}]", fontsize=8)
            ax.set_ylabel("cases", fontsize=8)
            ax.legend(fontsize=7)
        fig.tight_layout()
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
