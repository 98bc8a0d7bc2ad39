"""Validation of a joint against published experiments (docs/VALIDATION.md).

* :mod:`.data` reads the data sets shipped under ``mjjoint/data/validation/`` (each with a README
  stating its source, how the public copy was obtained, its terms and every transcription choice);
* :mod:`.corridor` builds corridors from per-specimen curves at fixed abscissae;
* :mod:`.segment` runs the segment test (pure moments under an axial preload) with the reference
  solver and the engine;
* :mod:`.elements` pulls each element law over its data's range;
* :mod:`.report` assembles the comparisons, the table, the JSON summary and the figures.
"""
