"""The reference's room ``dynamic``: C7 with its mass and inertia (MODEL.md §17): motion on the contact manifold
(``kinematics``), facets that open and close (``facet_events``), the dynamic reference (``dynamic``)."""
