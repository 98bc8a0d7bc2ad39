"""The deviation table of a comparison as text (DESIGN.md §5): per quantity, or per level of a chain."""

from __future__ import annotations

import math

from mjjoint.check.compare import Comparison

__all__ = ["format_table"]


def _verdict(passes: list[bool | None]) -> str:
    if all(p is None for p in passes):
        return "-"
    return "yes" if all(p is not False for p in passes) else "NO"


def _level_table(result: Comparison) -> list[str]:
    """Per level of a chain: γ, the contact point and F8 at the last load step, engine against reference,
    and the largest relative deviation over the history of the level's quantities."""
    e, r, q = result.engine, result.reference, result.quantities
    lines = [f"{'level':8} {'gamma_deg eng':>13} {'ref':>11} {'x23_mm eng':>11} {'ref':>10} {'x32_mm eng':>11} "
             f"{'ref':>10} {'F8_N eng':>10} {'ref':>10} {'max_rel':>10} {'(of)':8}  pass"]
    for k, name in enumerate(result.settings["levels"], start=1):
        own = {key.removeprefix(f"L{k}."): v for key, v in q.items() if key.startswith(f"L{k}.")}
        cells = [f"{math.degrees(e[f'L{k}.gamma'][-1]):13.6f}",
                 f"{math.degrees(r[f'L{k}.gamma'][-1]):11.6f}"]
        for col, scale, width in (("x23", 1e3, (11, 10)), ("x32", 1e3, (11, 10)), ("F8", 1.0, (10, 10))):
            cells += [f"{e[f'L{k}.{col}'][-1] * scale:{width[0]}.5f}", f"{r[f'L{k}.{col}'][-1] * scale:{width[1]}.5f}"]
        worst = max(own, key=lambda key: own[key]["max_rel"])
        lines.append(f"{name:8} {' '.join(cells)} {own[worst]['max_rel']:10.3e} {worst:8}  "
                     f"{_verdict([v['pass'] for v in own.values()])}")
    poses = {key: v for key, v in q.items() if key.startswith("V")}
    worst = max(poses, key=lambda key: poses[key]["max_rel"])
    lines.append(f"vertebra poses V*.x, V*.y, V*.theta: max_rel {poses[worst]['max_rel']:.3e} ({worst}), "
                 f"pass {_verdict([v['pass'] for v in poses.values()])}")
    return lines


def format_table(result: Comparison) -> str:
    """DESIGN.md §5's table: deviation per quantity, the bound and pass/fail; for a chain, per level."""
    s = result.settings
    lines = [f"{s['scene']}: {s['mode']}, {s['facet']} facets, {s['element_model']} model, velocity "
             f"{s['velocity_form'] if s['velocity'] else 'off'}, slack {'on' if s['slack'] else 'off'}, "
             f"{s['steps']} load steps (SI units)"]
    if "levels" in s:
        bound = next(iter({q["bound"] for q in result.quantities.values()}))
        lines.append(f"chain of {len(s['levels'])} levels; bound {'-' if bound is None else f'{bound:.0e}'} "
                     f"(relative, every quantity); values at t = {result.engine['t'][-1]:g} s")
        lines += _level_table(result)
    else:
        lines.append(f"{'quantity':10} {'max_abs':>12} {'max_rel':>12} {'bound':>9}  pass")
        for name, q in result.quantities.items():
            bound = "-" if q["bound"] is None else f"{q['bound']:.0e}"
            verdict = "-" if q["pass"] is None else ("yes" if q["pass"] else "NO")
            lines.append(f"{name:10} {q['max_abs']:12.4e} {q['max_rel']:12.4e} {bound:>9}  {verdict}")
    units = {"timestep": " s", "mass": " kg"}
    for key in ("against", "reference", "integrator", "timestep", "mass", "reference_substeps", "hazard",
                "reference_failure"):
        value = s.get(key)
        if isinstance(value, dict):  # a chain's masses, per vertebra
            value = ", ".join(f"{name} {v:.4g}" for name, v in value.items())
        if value is not None:
            lines.append(f"{key}: {value}{units.get(key, '')}")
    if s.get("unstable"):
        lines.append(f"unstable: the dynamic run diverged and was stopped: {s['instability']}")
    if s.get("against") == "quasistatic":
        lines.append("dynamic against quasistatic: the reference is massless; after a jump in the load rate (the "
                     "ramp's start) the vertebrae ring about its path, which can exceed the bound for a few ms (one "
                     "joint) to ≈ 100 ms (the six-level chain; assets/README.md, docs/CHAIN.md §7)")
    if s.get("facet_events") is not None:  # a dynamic run with facets that open, against the unilateral reference
        lines.append(f"facet events: reference {len(s['facet_events'])}, engine {len(s['engine_facet_events'])}")
    lines.append("every bound holds" if result.passed else "a bound is exceeded")
    return "\n".join(lines)
