"""The reference's room ``law``: the reference's own copy of Eq 2.1 (``law``), the ligament law through failure
(``ligament_law``, MODEL.md §18), MuJoCo's muscle actuator from its documentation (``muscle``)."""
