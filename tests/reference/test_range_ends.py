"""The reference's range checks judge each end of a channel's range apart (mjjoint_reference/quasistatic/history.py)."""

from __future__ import annotations

import numpy as np

from mjjoint_reference import SolverModel, load_joint
from mjjoint_reference.quasistatic.history import level_range_warnings
from tests.helpers import DATA


def test_a_channel_below_its_tested_range_at_the_start_gets_its_own_note_where_it_passes_the_upper_end():
    model = SolverModel(load_joint(DATA / "c7t1_paper.json"), (0.0, -12.0, 8.0))
    c = list(model.law.names).index("posterior_longitudinal_ligament.x")
    lo, hi = model.tested_lo[c], model.tested_hi[c]
    x = np.tile(0.5 * (lo + hi), (4, len(model.law.names)))  # every channel inside its range ...
    x[0, c], x[2, c], x[3, c] = lo - 0.001, hi + 0.001, hi + 0.002  # ... but this one: below, then above
    assert x[2, c] < model.law.hi[c]  # still on its rising branch: only the tested range is left
    notes = level_range_warnings(model, np.array([0.0, 1.0, 2.0, 3.0]), x, np.ones(4), np.zeros(4))
    mine = [n for n in notes if n.subject == "posterior_longitudinal_ligament.x"]
    assert [(n.kind, n.time, n.limit, n.count) for n in mine] == [("untested", 0.0, lo, 1), ("untested", 2.0, hi, 2)]
