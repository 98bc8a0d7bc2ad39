"""Transcribe the 72 neck muscles of the HYOID 1.2 OpenSim model into ``mjjoint/data/neck/muscles/hyoid12.json``.

Run once, on the model file of the public copy (``mjjoint/data/neck/muscles/README.md`` says which and how it was
obtained)::

    python -m mjjoint.tools.hyoid_muscles HYOID_1.2_ScaledStrenght_UpdatedInertia.osim [--out FILE]

It reads numbers only (the muscle parameters, the path points in their bodies' frames, the joints' offset frames)
and writes them in SI, as the file states them, with each body mapped to the mjjoint body it belongs to. Nothing of
the model's text or code is carried. ``tests/tools/test_hyoid_muscles.py`` checks the shipped file's structure and
rebuilds it from a small hand-written model.
"""

from __future__ import annotations

import argparse
import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path

from mjjoint.errors import InputError

SCHEMA = "mjjoint-muscles/1"
MUSCLE_TAG = "Millard2012EquilibriumMuscle"

#: OpenSim body of HYOID 1.2 -> the mjjoint body it belongs to. The thorax bodies (spine, rib cage, clavicles and
#: scapulae) are welded to one another in the model and are rigid with T1 in mjjoint's neck.
BODY_MAP = {
    "skull": "head",
    "jaw": "head",
    **{f"cerv{level}": f"C{level}" for level in range(1, 8)},
    **{name: "T1" for name in ("spine", "ribcage", "rclavicle", "lclavicle", "rscapula", "lscapula")},
}

PARAMETERS = {  # OpenSim property -> key in the file (SI)
    "max_isometric_force": "max_isometric_force_N",
    "optimal_fiber_length": "optimal_fiber_length_m",
    "tendon_slack_length": "tendon_slack_length_m",
    "pennation_angle_at_optimal": "pennation_angle_at_optimal_rad",
    "minimum_activation": "minimum_activation",
}


def _numbers(text: str | None, where: str) -> list[float]:
    try:
        values = [float(item) for item in (text or "").split()]
    except ValueError:
        raise InputError(where, "numbers", text) from None
    if not values or not all(math.isfinite(value) for value in values):
        raise InputError(where, "finite numbers", text)
    return values


def _body(socket: str, where: str) -> str:
    name = socket.rsplit("/", 1)[-1]
    if name not in BODY_MAP:
        raise InputError(where, f"a path point on one of the bodies {', '.join(sorted(BODY_MAP))}", name)
    return name


def _muscle(element: ET.Element, source: str) -> dict:
    name = element.attrib["name"]
    where = f"muscle {name}"
    record: dict = {"name": name, "side": "left" if name.endswith("_L") else "right",
                    "pair": name.removesuffix("_L")}
    for opensim, key in PARAMETERS.items():
        found = element.find(opensim)
        record[key] = None if found is None else _numbers(found.text, f"{where}.{opensim}")[0]
    velocity = element.find("max_contraction_velocity")
    record["max_contraction_velocity_per_s"] = None if velocity is None else _numbers(velocity.text, where)[0]
    curve = element.find("ActiveForceLengthCurve")
    if curve is not None:
        record["active_force_length"] = {child.tag: _numbers(child.text, f"{where}.{child.tag}")[0]
                                         for child in curve if child.text and child.text.strip()}
    path = []
    for point in element.iter("PathPoint"):
        body = _body(point.findtext("socket_parent_frame", ""), f"{where}.{point.attrib.get('name')}")
        location = _numbers(point.findtext("location"), f"{where}.{point.attrib.get('name')}.location")
        path.append({"opensim_body": body, "body": BODY_MAP[body], "location_m": location})
    if len(path) < 2:
        raise InputError(f"{where}.path", "at least 2 path points", len(path), source)
    if any(next(element.iter(tag), None) is not None for tag in ("ConditionalPathPoint", "MovingPathPoint",
                                                                   "PathWrap")):
        raise InputError(f"{where}.path", "fixed path points only (conditional, moving and wrapping ones are not "
                         "transcribed)", source=source)
    record["path"] = path
    return record


def _joint(element: ET.Element, source: str) -> dict:
    frames = {}
    for frame in element.find("frames") or []:
        frames[frame.attrib["name"]] = {
            "body": frame.findtext("socket_parent", "").rsplit("/", 1)[-1],
            "translation_m": _numbers(frame.findtext("translation"), f"{frame.attrib['name']}.translation"),
            "orientation_rad": _numbers(frame.findtext("orientation"), f"{frame.attrib['name']}.orientation"),
        }
    parent = frames.get(element.findtext("socket_parent_frame", ""))
    child = frames.get(element.findtext("socket_child_frame", ""))
    coordinates = {coordinate.attrib["name"]: float(coordinate.findtext("default_value", "0"))
                   for coordinate in element.iter("Coordinate")}
    return {"name": element.attrib["name"], "type": element.tag, "parent_offset": parent, "child_offset": child,
            "coordinate_defaults": coordinates}


def transcribe(model_file: Path) -> dict:
    """The muscles and joint frames of an OpenSim model file of HYOID 1.2, as ``hyoid12.json`` holds them."""
    source = str(model_file)
    try:
        root = ET.parse(model_file).getroot()
    except (OSError, ET.ParseError) as error:
        raise InputError("(file)", f"a readable OpenSim model ({error})", source=source) from None
    model = root.find("Model")
    if model is None:
        raise InputError("Model", "an OpenSim <Model> element", source=source)
    units = (model.findtext("length_units", "meters"), model.findtext("force_units", "N"))
    if units != ("meters", "N"):
        raise InputError("length_units, force_units", "meters and N", units, source)
    muscles = [_muscle(element, source) for element in model.iter(MUSCLE_TAG)]
    if not muscles:
        raise InputError(MUSCLE_TAG, "at least one muscle", 0, source)
    joints = [_joint(element, source) for element in model.find("JointSet/objects") or []]
    return {"schema": SCHEMA, "model": model.attrib.get("name"),
            "axes": "OpenSim body frames: x anterior, y superior, z right (lateral)",
            "body_map": BODY_MAP, "joints": joints, "muscles": muscles}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m mjjoint.tools.hyoid_muscles", description=__doc__.splitlines()[0])
    parser.add_argument("model", type=Path, help="the HYOID 1.2 .osim file")
    parser.add_argument("--out", type=Path, default=Path(__file__).parents[1] / "data" / "neck" / "muscles"
                        / "hyoid12.json")
    arguments = parser.parse_args(argv)
    try:
        text = json.dumps(transcribe(arguments.model), indent=1) + "\n"
    except InputError as error:
        parser.exit(2, f"error: {error}\n")
    partial = arguments.out.with_suffix(".partial")
    partial.write_text(text, encoding="utf-8")
    partial.replace(arguments.out)


if __name__ == "__main__":
    main()
