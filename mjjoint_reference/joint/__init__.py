"""The reference's room ``joint``: the joint description validated (``joint``), the facet curves (``curves``), C7's mass
properties (``inertial``), the joint prepared for solving (``model``: arrays, unknowns, the §5.1 initial state)."""
