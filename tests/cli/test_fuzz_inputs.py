"""Random bytes, random JSON and random CSV in every command's file arguments: no traceback, an exit status
that means what it says (0, 1, 2 or 3), nothing half-written and no ``MUJOCO_LOG.TXT`` left behind.

Each property draws a file's content and the command that reads it. Besides wholly random content, the JSON
strategy mutates one field of a valid joint (so the checks deep inside are reached), and the CSV strategy draws
headers that are valid and numbers that are not (NaN, infinities, 1e30, negative times). The examples per
property are the profile's count / 10 (20 under ``dev``, 120 under ``ci``): the commands are whole programs.
Dynamic runs are left out: a random history may span 1e6 s, which a dynamic run integrates (for minutes).
"""

from __future__ import annotations

import contextlib
import copy
import io
import json
import os
import tempfile
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mjjoint.cli.app import main
from tests.helpers import ASSETS, CIRCLE, DATA

_EXAMPLES = max(20, settings.default.max_examples // 10)
_JOINT = json.loads((DATA / "c7t1_paper.json").read_text())

#: command name -> (the file argument's suffix, argv built from the file and an output path stem)
COMMANDS = {
    "run --loads": (".csv", lambda f, o: ["run", CIRCLE, "--loads", f, "--out", o]),
    "compare SCENE": (".xml", lambda f, o: ["compare", f]),
    "compare --loads": (".csv", lambda f, o: ["compare", CIRCLE, "--loads", f]),
    "scene JOINT": (".json", lambda f, o: ["scene", f, "--out", o + ".xml"]),
    "scene --loads": (".csv", lambda f, o: ["scene", DATA / "c7t1_paper.json", "--loads", f, "--out", o + ".xml"]),
    "export-joint SCENE": (".xml", lambda f, o: ["export-joint", f, "--out", o + ".json"]),
    "reference JOINT": (".json", lambda f, o: ["reference", f, DATA / "loads_ramp.csv", "--out", o + ".csv"]),
    "reference LOADS": (".csv", lambda f, o: ["reference", DATA / "c7t1_paper.json", f, "--out", o + ".csv"]),
    "paper-study --loads": (".csv", lambda f, o: ["paper-study", "--loads", f, "--out", o]),
    "fit DATA": (".csv", lambda f, o: ["fit", f]),
    "fit --within": (".csv", lambda f, o: ["fit", _records_beside(f), "--within", f]),
    "chain DESCRIPTION": (".json", lambda f, o: ["chain", f, "--out", o + ".xml"]),
    "chain --loads": (".csv", lambda f, o: ["chain", ASSETS / "c2t1.json", "--loads", f, "--out", o + ".xml"]),
    "sweep SPEC (json)": (".json", lambda f, o: ["sweep", f, "--out", o + ".parquet", "--workers", "1"]),
    "sweep SPEC (toml)": (".toml", lambda f, o: ["sweep", f, "--out", o + ".parquet", "--workers", "1"]),
    "sweep-report RESULTS": (".parquet", lambda f, o: ["sweep-report", f, "--out", o]),
    "validate JOINT": (".json", lambda f, o: ["validate", f, "--out", o]),
}

def _records_beside(path: str) -> str:
    """A valid ligament records file in the folder of ``path`` (for the commands that need one besides it)."""
    import numpy as np

    from mjjoint.ligament.records import Record, write_records

    t = np.linspace(0.0, 0.1, 21)
    x = 0.05 * np.minimum(t, 0.1 - t) / 0.05
    out = Path(path).with_name("records.csv")
    write_records([Record("1", t, x, 5.0 + 900.0 * x + 3e4 * x**2)], out, units_stated="lb-in-s")
    return str(out)


_numbers = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**6, 10**6),
                     st.sampled_from([0, -12, 8, 1e30, -1e30, 1e-300, -0.002]))
_json_values = st.recursive(st.one_of(st.none(), st.booleans(), _numbers, st.text(max_size=8)),
                            lambda inner: st.one_of(st.lists(inner, max_size=4),
                                                    st.dictionaries(st.text(max_size=8), inner, max_size=4)),
                            max_leaves=12)


def _leaves(obj, path=()):
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _leaves(v, (*path, k))
    elif isinstance(obj, list):
        for k, v in enumerate(obj):
            yield from _leaves(v, (*path, k))
    yield path


@st.composite
def _mutated(draw, base: dict) -> bytes:
    """``base`` (a valid description) with one field (a leaf or a whole branch) replaced by a random value."""
    obj = copy.deepcopy(base)
    paths = [p for p in _leaves(obj) if p]
    path = draw(st.sampled_from(paths))
    node = obj
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = draw(_json_values)
    return json.dumps(obj).encode()


_SWEEP = {"schema": "mjjoint-sweep/1", "name": "f", "loads": str(DATA / "loads_ramp.csv"),
          "parameters": [{"name": "s", "op": "load_scale", "values": [1.0]}]}
_RAMP_ROWS = [[float(v) for v in line.split(",")] for line in (DATA / "loads_ramp.csv").read_text().splitlines()
              if line and line[0].isdigit()][:4]


@st.composite
def _mutated_loads(draw) -> bytes:
    """The first rows of the shipped ramp, stated in lb-in-s, with one number replaced by a random one."""
    rows = copy.deepcopy(_RAMP_ROWS[:draw(st.integers(1, 4))])
    k, c = draw(st.integers(0, len(rows) - 1)), draw(st.integers(0, 3))
    rows[k][c] = draw(_numbers)
    return ("# units: lb-in-s\nt,F13,F23,M3\n" + "\n".join(",".join(repr(float(v)) for v in r) for r in rows)
            + "\n").encode()


@st.composite
def _csv(draw) -> bytes:
    header = draw(st.sampled_from(["t,F13,F23,M3", "test,t,x,F", "test,t,x,F,xdot", "t,C7.F13,C7.F23,C7.M3",
                                   "t,F13", "", "x"]))
    units = draw(st.sampled_from(["", "# units: lb-in-s\n", "# units: N-m-s\n", "# units: furlong\n"]))
    width = max(1, header.count(",") + 1)
    rows = draw(st.lists(st.lists(_numbers, min_size=width, max_size=width), max_size=4))
    text = units + header + "\n" + "\n".join(",".join(repr(float(v)) for v in r) for r in rows) + "\n"
    return text.encode()


_content = st.one_of(st.binary(max_size=64), _json_values.map(lambda v: json.dumps(v).encode()), _csv(),
                     _mutated(_JOINT), _mutated(json.loads((ASSETS / "c2t1.json").read_text())), _mutated(_SWEEP),
                     _mutated_loads())
_SCENE = (ASSETS / "c7t1_circle.xml").read_text()


@st.composite
def _mutated_scene(draw) -> bytes:
    """The circle scene with one number of its MJCF replaced by a random one."""
    import re

    spans = [m.span() for m in re.finditer(r"-?\d+\.?\d*(?:e-?\d+)?", _SCENE)]
    a, b = draw(st.sampled_from(spans))
    return (_SCENE[:a] + repr(float(draw(_numbers))) + _SCENE[b:]).encode()


def _check_command(name: str, content: bytes) -> None:
    suffix, argv = COMMANDS[name]
    with tempfile.TemporaryDirectory() as tmp:
        here = os.getcwd()
        os.chdir(tmp)
        try:
            source = Path(tmp) / f"input{suffix}"
            source.write_bytes(content)
            out = str(Path(tmp) / "out" / "result")
            (Path(tmp) / "out").mkdir()
            err = io.StringIO()
            with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
                try:
                    code = main([str(a) for a in argv(str(source), out)])
                except SystemExit as exc:  # argparse's usage errors
                    code = exc.code
            text = err.getvalue()
            assert code in (0, 1, 2, 3), (name, code, text)
            assert "Traceback" not in text and "np.float64(" not in text, text
            left = sorted(p.name for p in (Path(tmp) / "out").iterdir())
            assert not [p for p in left if p.startswith(".")], (name, left)  # no temporary file left behind
            if code == 2:
                assert left == [], (name, left, text)  # bad input: nothing written
            assert not (Path(tmp) / "MUJOCO_LOG.TXT").exists()
        finally:
            os.chdir(here)


@pytest.mark.slow
@settings(max_examples=_EXAMPLES)
@given(name=st.sampled_from([n for n, (s, _) in COMMANDS.items() if s == ".csv"]), content=_content)
def test_random_csv_inputs(name, content):
    _check_command(name, content)


@pytest.mark.slow
@settings(max_examples=_EXAMPLES)
@given(name=st.sampled_from([n for n, (s, _) in COMMANDS.items() if s in (".json", ".toml")]), content=_content)
def test_random_json_inputs(name, content):
    _check_command(name, content)


@settings(max_examples=_EXAMPLES)
@given(name=st.sampled_from([n for n, (s, _) in COMMANDS.items() if s in (".xml", ".parquet")]),
       content=st.one_of(st.binary(max_size=64), _mutated_scene(),
                         st.sampled_from([b"<mujoco/>", b"<mujoco><worldbody/></mujoco>", b"<mujoco", b""])))
@pytest.mark.slow
def test_random_scene_and_results_inputs(name, content):
    _check_command(name, content)
