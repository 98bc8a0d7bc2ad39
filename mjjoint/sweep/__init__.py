"""Parametric studies: the sweep description, its operations, batched runs into Parquet, and the report."""
