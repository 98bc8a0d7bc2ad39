"""``mjjoint compare SCENE.xml``: engine and reference on one model and history, DESIGN.md §5's table."""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import warnings
from pathlib import Path

import mujoco

from . import units as unit_conversion
from .chain_scene import parse_chain
from .compare import Comparison, compare
from .configure import Options
from .dynamic import DEFAULT_TIMESTEP
from .errors import InputError
from .export import export_chain, export_joint
from .joint import parse_joint
from .loads import read_chain_loads, read_loads
from .params import SceneError, chain_levels
from .progress import progress_bar
from .quasistatic import HazardWarning


def add_engine_arguments(p: argparse.ArgumentParser, *, scene_optional: bool) -> None:
    """Scene, loads, mode, facet and physics options (shared by ``compare`` and ``run``)."""
    from .cli import add_physics_options

    if scene_optional:
        p.add_argument("scene", nargs="?", type=Path, help="MJCF scene (default: the C7-T1 scene)")
    else:
        p.add_argument("scene", type=Path, help="MJCF scene of an mjjoint joint")
    p.add_argument("--loads", type=Path, help="loads CSV t,F13,F23,M3 (default: the shipped ramp)")
    p.add_argument("--mode", choices=("quasistatic", "dynamic"), default="quasistatic",
                   help="an equilibrium per load step, or mj_step with C7's mass (default quasistatic)")
    p.add_argument("--facet", choices=("equality", "contact"), default="equality",
                   help="bilateral facet constraint like the paper's, or unilateral contact")
    p.add_argument("--timestep", type=_timestep, default=None, metavar="S",
                   help=f"MuJoCo time step of --mode dynamic [s] (default {DEFAULT_TIMESTEP:g}; lighter vertebrae "
                        "need a shorter one: the elements' forces are explicit)")
    add_physics_options(p, engine=True)


def _timestep(text: str) -> float:
    """``--timestep``: a positive number of seconds, at most 1 ms (the stiffest element modes need far less)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds in (0, 1e-3], got {text!r}") from None
    if not 0.0 < value <= 1e-3:
        raise argparse.ArgumentTypeError(f"expected a number of seconds in (0, 1e-3], got {text!r}")
    return value


def add_parser(sub) -> None:
    p = sub.add_parser("compare", help="run engine and reference on one scene and print the deviations",
                       description="Run the MuJoCo engine and the independent reference solver on the same "
                                   "model (the joint exported from the compiled scene) and load history, and "
                                   "print the deviation of gamma, x23, x32, F8 and every element force with "
                                   "the bound that applies. Exit status 0 when every bound holds, 1 when one "
                                   "is exceeded, 2 for bad input, 3 when a solver did not converge.")
    add_engine_arguments(p, scene_optional=False)
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    p.set_defaults(func=run)


def load_model(path: Path) -> mujoco.MjModel:
    """Compile a scene file, turning MuJoCo's errors into the project's."""
    if not path.is_file():
        raise SceneError(f"{path}: no such scene file")
    try:
        return mujoco.MjModel.from_xml_path(str(path))
    except ValueError as exc:
        raise SceneError(f"{path}: MuJoCo cannot load the scene: {exc}") from None


def scene_options(model: mujoco.MjModel, args: argparse.Namespace) -> Options:
    """The scene's own physics options (a chain's: chain-wide) with the command line's overrides."""
    from .cli import physics_overrides

    own = Options.of(parse_joint(export_joint(model))) if chain_levels(model) is None else \
        parse_chain(export_chain(model)).options
    return dataclasses.replace(own, **physics_overrides(args))


def run_comparison(args: argparse.Namespace, scene: Path) -> Comparison:
    """Engine and reference on ``scene`` (a joint or a chain) with the options of ``args``."""
    if args.timestep is not None and args.mode != "dynamic":
        raise InputError("--timestep", "to be given only with --mode dynamic (a quasi-static run has no time step)",
                         args.timestep)
    model = load_model(scene)
    options = scene_options(model, args)
    if chain_levels(model) is None:
        table, stated = read_loads(args.loads, unit_conversion.SI)
    else:
        table, stated = read_chain_loads(args.loads, export_chain(model))
    if stated != unit_conversion.SI:
        print(f"loads converted from {stated} to {unit_conversion.SI} (the scene's units)", file=sys.stderr)
    with progress_bar(len(table), f"engine ({args.mode})") as done, warnings.catch_warnings():
        warnings.simplefilter("ignore", HazardWarning)  # the table states the hazard
        result = compare(str(scene), table, mode=args.mode, facet=args.facet, options=options,
                         timestep=args.timestep or DEFAULT_TIMESTEP, progress=done)
    for line in result.warnings:
        print(f"mjjoint: warning: {line}", file=sys.stderr)
    return result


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
    for key in ("integrator", "timestep", "mass", "reference_substeps", "hazard"):
        value = s.get(key)
        if isinstance(value, dict):  # a chain's masses, per vertebra
            value = ", ".join(f"{name} {v:.4g}" for name, v in value.items())
        if value is not None:
            lines.append(f"{key}: {value}{units.get(key, '')}")
    if s.get("unstable"):
        lines.append(f"unstable: the dynamic run diverged and was stopped: {s['instability']}")
    if s["mode"] == "dynamic":
        lines.append("dynamic: the reference is massless; after a jump in the load rate (the ramp's start) the "
                     "vertebrae ring about its path, which can exceed the bound for a few ms (one joint) to ≈ 100 ms "
                     "(the six-level chain; assets/README.md, docs/CHAIN.md §7)")
    if "bound_note" in s:
        lines.append(s["bound_note"])
    else:
        lines.append("every bound holds" if result.passed else "a bound is exceeded")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    result = run_comparison(args, args.scene)
    if args.json:
        print(json.dumps(result.as_json(), indent=1))
    else:
        print(format_table(result))
    return 0 if result.passed else 1
