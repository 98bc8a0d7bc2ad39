"""The MuJoCo scene of a joint or a chain: built with MjSpec, its parameters, facets, options, export, edits; and
:func:`attach`, which puts one into another model (``mjjoint.scene.attach(spec, frame, neck=...)``)."""

from mjjoint.scene.attach import attach

__all__ = ["attach"]
