"""``mjjoint run`` writes what the README's first paragraph says it writes, and nothing else."""

from __future__ import annotations

import re

import pytest

from tests.helpers import CIRCLE, DATA, ROOT, run_cli


@pytest.mark.slow
def test_every_file_run_writes_is_named_in_the_readme(tmp_path, capsys):
    rows = [ln for ln in (DATA / "loads_ramp.csv").read_text().splitlines() if ln and not ln.startswith("#")][:5]
    loads = tmp_path / "short.csv"
    loads.write_text("# units: lb-in-s\n" + "\n".join(rows) + "\n")  # the ramp's first rows: a short run
    out = tmp_path / "run"
    assert run_cli(["run", CIRCLE, "--loads", str(loads), "--out", str(out)]) == 0
    written = {p.name for p in out.iterdir() if not p.name.startswith(".")}  # not the hidden manifest
    assert {"engine.csv", "reference.csv", "compare.json", "deviation.png"} <= written
    quick_start = ROOT.joinpath("README.md").read_text().split("Run the tests:")[0]
    named = set(re.findall(r"`([\w.]+\.(?:csv|json|png))`", quick_start))
    assert written - {"scene.png"} <= named  # the picture needs an offscreen renderer; named when written
    assert "scene.png" in named
