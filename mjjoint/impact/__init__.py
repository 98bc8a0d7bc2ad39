"""The neck in a crash (issue 14): a head on the chain, a driven T1, injury measures.

``pulse`` reads a T1 pulse (``eddy-pulse/1``), ``criteria`` computes Nij and NIC, ``run`` simulates the
head–neck scene under a pulse, ``report`` writes its CSV, JSON summary, figures and the NBDL comparison,
``batch`` steps many set-up cases together on native threads (what an impact sweep, :mod:`mjjoint.sweep.impact_run`,
runs its chunks on).
"""
