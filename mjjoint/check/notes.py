"""The range warnings of a run (where the solution leaves the model's range) as JSON objects and as one line.

The reference judges its solution at the load table's rows and returns one
:class:`mjjoint_reference.quasistatic.history.RangeNote` per kind and channel: a line of text that also carries the
first time, the value, the limit and at how many steps. ``compare --json`` and ``compare.json`` list them as objects
(:func:`warning_objects`); the command line prints one summary line (:func:`summary_line`) and, with
``--verbose``, every line.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence

__all__ = ["summary_line", "warning_objects"]

#: What each kind of note says, for the summary (singular, plural).
_KINDS = {"untested": ("deflection outside its constants' tested range", "deflections outside their constants' "
                       "tested ranges"),
          "off_branch": ("deflection off its law's rising branch", "deflections off their laws' rising branches"),
          "facet_tension": ("facet in tension", "facets in tension"),
          "small_angle": ("rotation beyond the small-angle limit", "rotations beyond the small-angle limit"),
          "failure": ("element beyond its failure force", "elements beyond their failure forces"),
          "rotation": ("level beyond the rotation limit", "levels beyond the rotation limit"),
          "damping": ("indefinite damping matrix", "indefinite damping matrices"),
          "growth": ("growing mode of the velocity term", "growing modes of the velocity term")}


def warning_objects(notes: Sequence[str]) -> list[dict]:
    """Each note as ``{"text", "kind", "subject", "time", "value", "limit", "unit", "count", "steps"}``
    (a plain line, without numbers, as ``{"text"}``)."""
    return [note.as_dict() if hasattr(note, "as_dict") else {"text": str(note)} for note in notes]


def summary_line(notes: Sequence[str], where: str = "--verbose or the JSON's warnings") -> str | None:
    """One line for all the notes: how many of each kind, the first time, and where the details are.

    Returns None when there are no notes.

    Examples
    --------
    >>> summary_line(["t = 0 s: something"], where="--verbose")
    "the solution leaves the model's range in 1 way (1 other), first at t = 0 s; details: --verbose"
    """
    if not notes:
        return None
    kinds = Counter(getattr(note, "kind", "other") for note in notes)
    parts = []
    for kind, n in kinds.items():
        one, many = _KINDS.get(kind, ("other", "others"))
        parts.append(f"{n} {one if n == 1 else many}")
    times = [note.time for note in notes if hasattr(note, "time")]
    first = f"t = {min(times):.6g} s" if times else str(notes[0]).split(":", 1)[0]
    ways = "way" if len(notes) == 1 else "ways"
    return f"the solution leaves the model's range in {len(notes)} {ways} ({', '.join(parts)}), first at {first}; " \
           f"details: {where}"
