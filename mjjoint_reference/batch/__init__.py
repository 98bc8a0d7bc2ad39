"""The reference's room ``batch``: many cases of one topology vectorised over cases (``batch``, the sweeps' fast
path)."""
