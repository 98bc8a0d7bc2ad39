"""The shipped studies give the Parquet values they gave before the sweep framework became one (issue 21).

``data/chapter5_values.json`` and ``data/impact_sweep_values.json`` were written by the code of commit fa06589
(two sweep systems), from ``mjjoint/data/study_chapter5.toml`` (every column; histories every 10th row and the
last) and from the impact sweep of ``tests/impact/test_sweep.py`` (two cases, 10 ms). Numbers are compared, not
bytes: the file layout may change, the values may not (the solver's iteration counts: only on the versions they were
recorded with, tests/recorded_versions.py). The impact values were recorded again when the tissue plugin's component
model came to map its forces through one wrench per body (``mjjoint/engine/native/tissue.c``, a change of rounding
only): against the earlier recording every value within 4.9e-9 of itself (Fz's minimum) but the NIC, the noise of a
neck at rest (6.6e-10 against 2.1e-9 m²/s²), all within :data:`IMPACT_OTHER_RELEASE_RTOL`. They were recorded
again when the impact run came to record the rigid facets' accelerations and forces at each row instead of MuJoCo's
soft constraint's (``mjjoint/engine/exact_facets.py``, docs/MODEL.md §17.4; the trajectory unchanged): the values of
the acceleration level move by at most 2.5e-5 of themselves (Fx's minimum; the facet force peaks 2.0e-5, Fz's maximum
9.7e-6, the Nij 6.8e-6), the facet-tension warnings' forces in their fifth digit, the NIC, the noise of a neck at rest,
from 2.1e-9 to −1.2e-8 m²/s². The Chapter V values were recorded again on the development machine whose CPU kernels
``tests/recorded_versions.py`` names (the first recording's machine chose other kernels): every value within 9.1e-13
of itself (γ's history), two cases' Newton iteration counts by one (127 → 128, 121 → 120).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from mjjoint.resources import data_path, scene_path
from mjjoint.sweep.impact_run import run_impact_sweep
from mjjoint.sweep.impact_spec import parse_impact_sweep
from mjjoint.sweep.run import run_sweep
from mjjoint.sweep.spec import load_spec
from tests.recorded_versions import on_recorded_versions

DATA = Path(__file__).parent / "data"


#: Columns that count a solver's work, not a result: exact on the recorded versions, not compared on others (a
#: last-bit change may take one Newton iteration more or less to the same tolerance).
SOLVER_COUNTS = ("iterations",)


QUASISTATIC_OTHER_RELEASE_RTOL = 1e-10
"""The study's numbers on versions other than the recorded ones: the reference's Newton stops at a relative step of
1e-12 (``STEP_TOL``), so another release's rounding moves a result by a few of those over a history's load steps
(numpy 1.24 and scipy 1.15: 3.5e-12, a rotation history)."""

IMPACT_OTHER_RELEASE_RTOL = 1e-6
"""The impact sweep's numbers on another MuJoCo release, relative and absolute (SI: N, m, rad, m²/s²): its
constraint solver and rounding through thousands of RK4 steps (MuJoCo 4.0.1: 5.6e-10 of a facet force peak; an NIC
of 1.7e-9 against 6.6e-10 m²/s², both the noise of a neck at rest); as tests/impact/test_settings.py's
OTHER_RELEASE_TOL."""


def _same(got, want, key, other_release_rtol: float = QUASISTATIC_OTHER_RELEASE_RTOL,
          other_release_atol: float = 1e-12):
    exact = on_recorded_versions()
    if key in SOLVER_COUNTS and not exact:
        return
    tol, floor = (1e-12, 1e-12) if exact else (other_release_rtol, other_release_atol)
    if isinstance(want, float):
        assert got is not None and math.isclose(got, want, rel_tol=tol, abs_tol=floor), (key, got, want)
    elif isinstance(want, list) and want and isinstance(want[0], float):
        np.testing.assert_allclose(got, want, rtol=tol, atol=floor, err_msg=key)
    else:
        assert got == want, (key, got, want)


@pytest.mark.slow
@pytest.mark.versions
def test_the_chapter5_study_gives_its_values(tmp_path):
    before = json.loads((DATA / "chapter5_values.json").read_text())["rows"]
    path = tmp_path / "chapter5.parquet"
    run_sweep(load_spec(data_path("study_chapter5.toml")), path, workers=1, progress=False)
    rows = pq.read_table(path).to_pylist()
    assert len(rows) == len(before) == 73
    for got, want in zip(rows, before, strict=True):
        assert set(got) == set(want)
        for key, value in want.items():
            _same([*got[key][::10], got[key][-1]] if key.startswith("hist.") else got[key], value, key)


@pytest.mark.slow
@pytest.mark.versions
def test_an_impact_sweep_gives_its_values(tmp_path):
    saved = json.loads((DATA / "impact_sweep_values.json").read_text())
    t = np.linspace(0.0, 0.02, 41)
    s = t / 0.02
    rows = "\n".join(f"{a:.6g},{b:.8g},{c:.8g},{d:.8g}" for a, b, c, d in
                     zip(t * 1e3, -12.0 * s, 3.0 * s, 0.15 * s**2 * (3 - 2 * s), strict=True))
    (tmp_path / "pulse.csv").write_text(f"# units: t=ms ax=g az=g theta=rad\nt,ax,az,theta\n{rows}\n")
    spec = parse_impact_sweep(saved["description"], tmp_path)
    path, _ = run_impact_sweep(spec, json.loads(scene_path("head_neck.json").read_text()), tmp_path / "s.parquet")
    got_rows = pq.read_table(path).to_pylist()
    assert len(got_rows) == len(saved["rows"]) == 2
    for got, want in zip(got_rows, saved["rows"], strict=True):
        assert set(got) - {"wall_s"} == set(want)
        for key, value in want.items():
            _same(got[key], value, key, IMPACT_OTHER_RELEASE_RTOL, IMPACT_OTHER_RELEASE_RTOL)
