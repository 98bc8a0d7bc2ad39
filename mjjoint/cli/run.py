"""``mjjoint run``: the main job — the engine on a scene, the reference on the same model, the
comparison table, result files and figures."""

from __future__ import annotations

import argparse
import importlib.util
import json
from pathlib import Path

import mujoco
import numpy as np

from mjjoint.check.compare import Comparison
from mjjoint.check.table import format_table
from mjjoint.cli.commands import summary
from mjjoint.cli.compare import EXIT_STATUSES, add_engine_arguments, exit_status, run_comparison
from mjjoint.engine.scene import Scene
from mjjoint.model.element_forces import axial_forces
from mjjoint.model.geometry import to_mj
from mjjoint.model.joint import parse_joint
from mjjoint.output.files import check_output_folder, staged_folder, write_text_atomic
from mjjoint.output.labels import picture_note
from mjjoint.output.labels import scene_labels as picture_labels
from mjjoint.output.render import render_scene
from mjjoint.resources import scene_path
from mjjoint.scene.export import export_joint
from mjjoint.scene.load import load_model
from mjjoint_reference import write_csv_atomic


def add_parser(sub) -> None:
    p = sub.add_parser("run", help=summary("run"),
                       description="Run a scene in MuJoCo (quasi-static or dynamic) and the independent "
                                   "reference on the same model and load history; write engine.csv, "
                                   "reference.csv, compare.json, figures of the rotation angle, the contact "
                                   "point and the element forces (engine and reference overlaid) and a "
                                   "picture of the scene into the output folder. On a chain scene (mjjoint "
                                   "chain) the table is per level and the figure rotation_levels.png shows "
                                   "every level's rotation. " + EXIT_STATUSES)
    add_engine_arguments(p, scene_optional=True)
    p.add_argument("--out", type=Path, default=Path("mjjoint_run"), help="output folder (default mjjoint_run)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    check_output_folder(args.out, "--out")
    scene = args.scene or scene_path()
    result = run_comparison(args, scene)
    with staged_folder(args.out) as out:  # all or none; files of an older run there it does not write go
        written = _write(scene, result, out)
    print(format_table(result))
    print(f"wrote into {args.out}/: {', '.join(written)}")
    return exit_status(result)


def _write(scene: Path, result: Comparison, out: Path) -> list[str]:
    """Write the run's files into ``out``; returns their names."""
    if "levels" not in result.settings:  # along each element's line, tension +: in the CSVs and the forces figure
        joint = parse_joint(export_joint(load_model(Path(scene))))
        for cols in (result.engine, result.reference):
            cols.update(axial_forces(cols, joint))
    write_csv_atomic(out / "engine.csv", result.engine, [f"mjjoint engine ({result.settings['mode']}); units N-m-s"])
    write_csv_atomic(out / "reference.csv", result.reference, ["mjjoint reference solver (full); units N-m-s"])
    write_text_atomic(out / "compare.json", json.dumps(result.as_json(), indent=1) + "\n")
    written = ["engine.csv", "reference.csv", "compare.json"]
    if importlib.util.find_spec("matplotlib") is None:
        print("figures skipped: matplotlib is not installed (pip install 'mjjoint[figures]')")
    else:
        label = f"{scene.name}, {result.settings['mode']}"
        if "levels" in result.settings:
            written.append(_level_rotations(result, out / "rotation_levels.png", label).name)
        else:
            from mjjoint.output.plots import plot_run

            ids = [int(name[1:-4]) for name in result.quantities if name.startswith("f") and name.endswith("_mag")]
            bounds = {name: q["bound"] for name, q in result.quantities.items() if q["bound"] is not None}
            figures = plot_run(result.engine, result.reference, out, element_ids=ids, units="N-m-s", label=label,
                               bounds=bounds)
            written += [p.name for p in figures]
    picture = _scene_picture(scene, out / "scene.png")
    if picture is None:
        print("scene picture skipped: no offscreen renderer (EGL or OSMesa) works on this machine")
    else:
        written.append(picture.name)
    return written


def _level_rotations(result: Comparison, path: Path, label: str) -> Path:
    """Rotation γ of every level of a chain against time, engine and reference overlaid (one panel per level)."""
    from mjjoint.output.plots import Panel, Series, plot_vs_time

    panels = []
    for k, name in enumerate(result.settings["levels"], start=1):
        series = [Series(who, 1e3 * cols["t"], cols[f"L{k}.gamma_deg"])
                  for who, cols in (("engine", result.engine), ("reference", result.reference))]
        panels.append(Panel(f"level {name} (flexion +)", "γ [deg]", series))
    return plot_vs_time(path, f"Rotation per level: {label}", panels, ncols=2)


def _scene_picture(scene: Path, path: Path) -> Path | None:
    """A labelled picture of the scene (a joint or a whole chain) in its home (section 5.1) state, or None
    where no renderer works."""
    sc = Scene(str(scene))
    sc.reset()
    mujoco.mj_forward(sc.model, sc.data)
    return render_scene(sc.model, sc.data, path, labels=scene_labels(sc),
                        note=picture_note(sc.levels[-1].name, len(sc.levels)))


def scene_labels(sc: Scene) -> list[tuple[str, np.ndarray]]:
    """The picture's labels (:func:`mjjoint.output.labels.scene_labels`) of ``sc`` in its state: every vertebra,
    and the parts of the joint (of a chain, its top level)."""
    m, d = sc.model, sc.data
    level, state = sc.levels[-1], sc.states()[-1]
    vertebrae = sc.chain.vertebrae if sc.chain is not None else (m.body(1).name, level.superior)
    origin, frame = level.frame(d)
    name = level.name or f"{level.superior}-{vertebrae[0]}"
    return picture_labels(m, d, vertebrae=vertebrae, fixed=vertebrae[0], level=name, prefix=level.prefix,
                          superior=level.superior, elements=[(e.id, e.name) for e in level.joint.elements],
                          contact=to_mj(origin + frame @ state.contact))
