"""Run a sweep's cases, whatever their kind, into a Parquet file written incrementally and resumable.

Work is cut into *chunks* of ``chunk_size`` consecutive case ids (fixed by the description), solved on the
local cores (:class:`concurrent.futures.ProcessPoolExecutor`; ``workers=1`` runs in this process) or on an
existing Dask cluster (``scheduler=ADDRESS``, dask.distributed). A chunk is the unit of work and of writing.
What a chunk's cases are and how they are solved is the sweep's kind (:class:`SweepKind`: a joint sweep,
:mod:`mjjoint.sweep.run`; an impact sweep, :mod:`mjjoint.sweep.impact_run`).

On-disk layout of ``RESULTS`` (e.g. ``study.parquet``)::

    RESULTS.parts/manifest.json        the sweep's fingerprint and size (written first)
    RESULTS.parts/chunk-000017.parquet one file per finished chunk: one record per case
    RESULTS                            the final file: all records sorted by case_id

Only the process that runs the sweep writes, each part into a temporary file renamed into place,
so a part file is either complete or absent whatever kills the run (SIGKILL included). A rerun
of the same sweep computes only the chunks without a part file; when all are there it compacts
them into ``RESULTS`` (sorted by ``case_id``, deterministic metadata; so the file equals an
uninterrupted run's byte for byte) and removes ``RESULTS.parts``. A rerun against a complete
``RESULTS`` of the same sweep does nothing; another sweep's results are never overwritten.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
from collections.abc import Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import pyarrow as pa
import pyarrow.parquet as pq

from mjjoint.errors import InputError
from mjjoint.output.files import write_text_atomic
from mjjoint.output.progress import progress_bar
from mjjoint.sweep.combine import Case

__all__ = ["SweepKind", "SweepRun", "parts_dir", "run_cases", "write_parquet_atomic"]


class SweepKind(Protocol):
    """What the runner needs of a sweep: its cases and how to solve a chunk of them (picklable for the pool)."""

    name: str
    cases: tuple[Case, ...]
    chunk_size: int
    fingerprint: str

    def schema(self) -> pa.Schema | None:
        """The record schema with the sweep's metadata, or None: inferred from the records
        (then :meth:`metadata` gives the metadata)."""

    def metadata(self) -> dict[bytes, bytes]:
        """The file's schema metadata (compared on a rerun: the same sweep's results or another's)."""

    def solve(self, cases: Sequence[Case], threads: int | None) -> list[dict]:
        """One record per case, in order; never raises for a bad case (its record carries the error)."""

    def failures(self, table: pa.Table) -> int:
        """The number of cases in ``table`` that failed."""


@dataclass(frozen=True)
class SweepRun:
    """What :func:`run_cases` did: cases in the sweep, computed now, and failed (in the file)."""

    path: Path
    cases: int
    computed: int
    failed: int


def parts_dir(results: Path) -> Path:
    """The folder of part files beside ``results``."""
    return results.with_name(results.name + ".parts")


def write_parquet_atomic(table: pa.Table, path: Path) -> None:
    """Write ``table`` to ``path`` complete or not at all (a temporary file renamed into place)."""
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        pq.write_table(table, tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def _solve(kind: SweepKind, cases: Sequence[Case], threads: int | None) -> list[dict]:
    return kind.solve(cases, threads)


def _execute(kind: SweepKind, chunks: list, todo: list[int], scheduler: str | None,
             workers: int) -> Iterator[tuple[int, list[dict]]]:
    if scheduler is not None:
        from distributed import Client
        from distributed import as_completed as dask_completed

        with Client(scheduler) as client:
            shared = client.scatter(kind, broadcast=True)
            futures = {client.submit(_solve, shared, chunks[k], None, pure=False): k for k in todo}
            for future in dask_completed(futures):
                yield futures[future], future.result()
        return
    workers = max(1, min(workers, len(todo)))  # no idle worker: its cores go to the chunks' native threads
    # a chunk that steps its cases on native threads gets the cores the worker processes leave
    threads = max(1, (os.cpu_count() or 1) // workers)
    if workers == 1:
        for k in todo:
            yield k, kind.solve(chunks[k], threads)
        return
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futures = {pool.submit(_solve, kind, chunks[k], threads): k for k in todo}
        for future in as_completed(futures):
            yield futures[future], future.result()


def _table(kind: SweepKind, records: list[dict]) -> pa.Table:
    schema = kind.schema()
    if schema is not None:
        return pa.Table.from_pylist(records, schema=schema)
    names: list[str] = []
    for rec in records:
        names += [k for k in rec if k not in names]
    return pa.table({k: [rec.get(k) for rec in records] for k in names}).replace_schema_metadata(kind.metadata())


def _compacted(kind: SweepKind, parts: list[Path]) -> pa.Table:
    schema = kind.schema()
    if schema is not None:
        table = pa.concat_tables([pq.read_table(p, schema=schema) for p in parts])
        return table.sort_by("case_id").replace_schema_metadata(schema.metadata)
    records = sorted((r for p in parts for r in pq.read_table(p).to_pylist()), key=lambda r: r["case_id"])
    return _table(kind, records)


def _metadata(kind: SweepKind) -> dict[bytes, bytes]:
    schema = kind.schema()
    return dict(schema.metadata) if schema is not None else kind.metadata()


def run_cases(kind: SweepKind, out: str | Path, *, scheduler: str | None = None, workers: int | None = None,
              progress: bool = True) -> SweepRun:
    """Run (or resume) every case of ``kind`` into the Parquet file ``out`` (layout: module docstring).

    Parameters
    ----------
    kind : SweepKind
    out : path-like
        The results file.
    scheduler : str, optional
        Address of a running dask.distributed scheduler; default: the local cores.
    workers : int, optional
        Local worker processes (default ``os.cpu_count()``; 1 runs in this process).
    progress : bool
        Show a progress bar over the cases (on a terminal).

    Raises
    ------
    InputError
        If ``out`` (or its part folder) holds another sweep's results.
    """
    out = Path(out)
    metadata = _metadata(kind)
    if out.exists():
        try:
            found = pq.read_schema(out).metadata
        except (pa.ArrowInvalid, OSError):
            raise InputError("--out", "a new path or this sweep's own Parquet results", f"{out}: not a Parquet file",
                             source=str(out)) from None
        if found != metadata:
            raise InputError("--out", "a new path or this sweep's own results (the file holds another sweep's)",
                             str(out))
        return SweepRun(out, len(kind.cases), 0, kind.failures(pq.read_table(out)))
    parts = parts_dir(out)
    parts.mkdir(parents=True, exist_ok=True)
    manifest = parts / "manifest.json"
    stamp = {"fingerprint": kind.fingerprint, "cases": len(kind.cases), "chunk_size": kind.chunk_size}
    if manifest.exists():
        if json.loads(manifest.read_text(encoding="utf-8")) != stamp:
            raise InputError("--out", "a new path (its part folder holds another sweep's partial results)", str(out))
    else:
        write_text_atomic(manifest, json.dumps(stamp, indent=1) + "\n")
    for stale in parts.glob(".chunk-*.tmp-*"):
        stale.unlink()
    cases = list(kind.cases)
    chunks = [cases[i:i + kind.chunk_size] for i in range(0, len(cases), kind.chunk_size)]
    todo = [k for k in range(len(chunks)) if not (parts / f"chunk-{k:06d}.parquet").is_file()]
    finished = len(cases) - sum(len(chunks[k]) for k in todo)
    computed = 0
    bar_context = progress_bar(len(cases), f"sweep {kind.name}") if progress else contextlib.nullcontext(_silent)
    with bar_context as bar:
        bar(finished)
        for k, records in _execute(kind, chunks, todo, scheduler, workers or os.cpu_count() or 1):
            write_parquet_atomic(_table(kind, records), parts / f"chunk-{k:06d}.parquet")
            finished += len(records)
            computed += len(records)
            bar(finished)
    table = _compacted(kind, sorted(parts.glob("chunk-*.parquet")))
    if table["case_id"].to_pylist() != list(range(len(cases))):
        raise RuntimeError(f"{parts}: the part files do not hold every case exactly once")
    write_parquet_atomic(table, out)
    shutil.rmtree(parts)
    return SweepRun(out, len(cases), computed, kind.failures(table))


def _silent(_: int) -> None:
    """The progress callback of a run without a bar."""
