"""The reference phase of a comparison reports its progress (the command line's second bar)."""

from __future__ import annotations

from mjjoint.check.compare import DYNAMIC_REFERENCE_REFINEMENT, compare
from mjjoint.model.loads import read_loads
from tests.helpers import CIRCLE


def test_reference_progress_counts_every_reference_step():
    table, _ = read_loads(None)
    # the quasi-static reference counts its steps (a dynamic run's massless reference: the subdivided ones)
    for mode, refine in (("quasistatic", 1), ("dynamic", DYNAMIC_REFERENCE_REFINEMENT)):
        engine, reference = [], []
        compare(CIRCLE, table[:4], mode=mode, against="quasistatic" if mode == "dynamic" else None,
                progress=engine.append, reference_progress=reference.append)
        assert engine[-1] == 4
        assert reference == list(range(1, 3 * refine + 2))
