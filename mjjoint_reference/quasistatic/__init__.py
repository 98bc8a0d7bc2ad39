"""The reference's room ``quasistatic``: one joint's quasi-static history (MODEL.md §9) with the full 31-unknown and the
reduced systems (``full``, ``reduced``), what one step needs (``step``), the line search, the velocity-term hazard,
bilateral stepping (``history``), unilateral facets (``unilateral``) and the entry point ``solve_history``
(``solve``)."""
