"""The reference's room ``head_neck``: the head and the C0–C2 hinge (``head``), T1's prescribed motion from a pulse
(``base_motion``), the head–neck dynamic reference (``head_neck``, docs/CHAIN.md §8.1)."""
