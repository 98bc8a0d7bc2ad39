"""Parametric studies, one framework for every kind of case: parameters, combine rules, cases and the Parquet/Dask
runner with resume (``parameters``, ``combine``, ``runner``); joint sweeps (``spec``, ``ops``, ``outputs``, ``run``,
``report``) and impact sweeps (``impact_spec``, ``impact_run``) are its two kinds (docs/SWEEP.md)."""
