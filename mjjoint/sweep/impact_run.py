"""An impact sweep's cases run: the impact kind of :mod:`mjjoint.sweep.runner` (chunks, part files, resume).

Each case (:mod:`mjjoint.sweep.impact_spec`) is its own head–neck scene, built from the case's chain description
as ``mjjoint chain`` builds it (the same MJCF text, compiled; the cases of a chunk with one description share the
build and get copies), under the case's pulse. The chunks are shared out to worker processes (``workers``), and a
chunk's cases step together on the native threads its process is given
(:func:`mjjoint.impact.batch.run_impact_cases`), so everything a case costs, its set-up and its rows recorded in
Python included, runs beside the other chunks; a case's columns are the single run's (tested:
``tests/impact/test_sweep.py`` against single ``run_impact`` runs, and whatever the number of workers).

Record columns: ``case_id``, ``param.NAME`` per parameter, ``out.NAME`` per summary output (:data:`OUTPUTS`, then
``out.LEVEL.rotation_peak_deg`` per level and ``out.LEVEL.ELEMENT.peak_N`` per element; all before the case's validity
horizon ``out.valid_until_s``), ``diverged`` (the run left physics and was stopped), ``stopped_at_s``,
``stop_reason``, ``start_stable`` (the static start's stability), ``steps``, ``wall_s`` (the batch's stepping time
shared equally), ``error`` (why a case could not start, else null) and ``warnings``. The schema metadata key
``mjjoint.impact_sweep`` holds the sweep description.
The file is written complete or not at all; a rerun of the same sweep computes only the chunks without a part
file (:mod:`mjjoint.sweep.runner`).
"""

from __future__ import annotations

import contextlib
import copy
import hashlib
import json
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from mjjoint.engine.scene import Scene
from mjjoint.errors import MjjointError
from mjjoint.impact.batch import run_impact_cases
from mjjoint.impact.report import summary, valid_rows
from mjjoint.impact.run import ImpactCase, ImpactResult
from mjjoint.output.progress import progress_bar
from mjjoint.scene.build import scene_xml
from mjjoint.scene.chain import parse_chain
from mjjoint.scene.head_neck import build_head_neck_spec, parse_head
from mjjoint.scene.muscles import muscle_bodies, parse_muscles
from mjjoint.sweep.combine import Case
from mjjoint.sweep.impact_spec import DEFAULT_CHUNK_SIZE, ImpactSweepSpec, case_description, case_pulse
from mjjoint.sweep.runner import run_cases

__all__ = ["METADATA_KEY", "OUTPUTS", "ImpactSweep", "case_record", "case_scene", "run_impact_sweep"]

METADATA_KEY = b"mjjoint.impact_sweep"

OUTPUTS: dict[str, Callable[[dict], float]] = {
    "head_rotation_peak_deg": lambda s: s["head"]["rotation_peak_deg"],
    "head_rotation_peak_time_s": lambda s: s["head"]["rotation_peak_time_s"],
    "head_angular_velocity_peak_rad_s": lambda s: s["head"]["angular_velocity_peak_rad_s"],
    "head_cg_acceleration_x_peak_g": lambda s: s["head"]["cg_acceleration_x_peak_g"],
    "Fx_min_N": lambda s: s["upper_neck"]["Fx_range_N"][0], "Fx_max_N": lambda s: s["upper_neck"]["Fx_range_N"][1],
    "Fz_min_N": lambda s: s["upper_neck"]["Fz_range_N"][0], "Fz_max_N": lambda s: s["upper_neck"]["Fz_range_N"][1],
    "My_min_Nm": lambda s: s["upper_neck"]["My_range_Nm"][0], "My_max_Nm": lambda s: s["upper_neck"]["My_range_Nm"][1],
    "c0c2_rotation_max_deg": lambda s: s["upper_neck"]["c0c2_rotation_range_deg"][1],
    "nij": lambda s: s["nij"]["value"],
    "nic_m2_s2": lambda s: s["nic"]["max_m2_s2"],
    "valid_until_s": lambda s: s["validity"]["valid_until_s"],
}
"""Summary outputs of every case (:func:`mjjoint.impact.report.summary`'s figures: before the case's validity
horizon, ``valid_until_s``)."""


def case_scene(description: Mapping[str, Any], facet: str = "equality") -> Scene:
    """The head–neck scene of a chain description with a ``head``, as ``mjjoint chain`` writes it (the MJCF text,
    compiled), in facet mode ``facet``."""
    chain, head = parse_chain(description), parse_head(description["head"])
    muscles = (parse_muscles(description["muscles"], muscle_bodies(chain.vertebrae, head.upper_neck.atlas is not None))
               if "muscles" in description else None)
    spec = build_head_neck_spec(chain, head, muscles=muscles)
    return Scene(mujoco.MjModel.from_xml_string(scene_xml(spec, "")), facet=facet)


def case_record(result: ImpactResult, values: Mapping[str, float]) -> dict[str, Any]:
    """One Parquet record of a finished case: its parameters, :data:`OUTPUTS`, per-level and per-element peaks."""
    s = summary(result, scene="", pulse="", corridors=None)
    rec: dict[str, Any] = {f"param.{k}": float(v) for k, v in values.items()}
    rec.update({f"out.{k}": float(f(s)) for k, f in OUTPUTS.items()})
    rec["out.nij_mode"] = s["nij"]["mode"]
    rows = valid_rows(result)  # the summary's rows: before the validity horizon
    margins = s["element_margins"]["levels"]
    for k, name in enumerate(result.level_names, start=1):
        rec[f"out.{name}.rotation_peak_deg"] = s["level_rotation_peak_deg"][name]
        for element, entry in margins[name].items():
            rec[f"out.{name}.{element}.peak_N"] = entry["peak_N"]
        rec[f"out.{name}.F8_peak_N"] = float(np.max(np.abs(result.columns[f"L{k}.F8"][:rows])))  # not in the summary
    rec.update(diverged=bool(result.diverged), stopped_at_s=result.stopped_at, stop_reason=result.stop_reason,
               start_stable=bool(result.start_omega2 > 0.0), steps=int(result.steps),
               wall_s=float(result.wall_s), error=None, warnings=list(result.warnings))
    return rec


def _failed(values: Mapping[str, float], error: str) -> dict[str, Any]:
    return {**{f"param.{k}": float(v) for k, v in values.items()}, "error": error, "warnings": []}


@dataclass(frozen=True)
class ImpactSweep:
    """An impact sweep on a head–neck chain description, as the runner's kind
    (:class:`mjjoint.sweep.runner.SweepKind`; ``progress``, in this process only, is called with each pulse row
    done)."""

    spec: ImpactSweepSpec
    description: Mapping[str, Any]
    progress: Callable[[int], None] | None = field(default=None, compare=False)
    name: str = "impact"

    @property
    def cases(self) -> tuple[Case, ...]:
        return self.spec.cases

    @property
    def chunk_size(self) -> int:
        return self.spec.chunk_size or DEFAULT_CHUNK_SIZE

    @property
    def fingerprint(self) -> str:
        """SHA-256 of the sweep, the chain description and the pulse: what the results depend on."""
        p = self.spec.pulse
        text = json.dumps({"sweep": self.spec.as_dict(), "description": self.description,
                           "pulse": [p.t.tolist(), p.ax.tolist(), p.az.tolist(), p.theta.tolist()]}, sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()

    def schema(self) -> None:
        """None: the columns follow the description's levels and elements (inferred from the records)."""

    def metadata(self) -> dict[bytes, bytes]:
        return {METADATA_KEY: json.dumps({**self.spec.as_dict(), "fingerprint": self.fingerprint}).encode()}

    def solve(self, cases: Sequence[Case], threads: int | None) -> list[dict[str, Any]]:
        """One record per case: a case that cannot start (its scene, its static start or its first row fails: any
        :class:`MjjointError`) is recorded with its ``error``; the others run together."""
        records: dict[int, dict[str, Any]] = {}
        ready: list[tuple[Case, ImpactCase]] = []
        built: dict[str, Scene] = {}  # one scene per distinct description; the cases of it get copies
        for case in cases:
            case_desc = case_description(self.description, self.spec, case)
            try:
                key = json.dumps(case_desc, sort_keys=True)
                if key not in built:
                    built[key] = case_scene(case_desc, self.spec.facet)
                scene = copy.deepcopy(built[key])
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")  # the case's warnings are its result's
                    ready.append((case, ImpactCase(scene, case_pulse(self.spec, case), timestep=self.spec.timestep,
                                                   integrator=self.spec.integrator, duration=self.spec.duration)))
            except MjjointError as exc:  # this case's scene, static start or first row: recorded, the others run
                records[case.case_id] = {"case_id": case.case_id,
                                         **_failed(case.values, f"{type(exc).__name__}: {exc}")}
        with warnings.catch_warnings(record=True):
            warnings.simplefilter("always")
            results = run_impact_cases([c for _, c in ready], nthread=self.spec.threads or threads,
                                       progress=self.progress)
        for (case, _), result in zip(ready, results, strict=True):
            records[case.case_id] = {"case_id": case.case_id, **case_record(result, case.values)}
        return [records[c.case_id] for c in cases]

    def failures(self, table: pa.Table) -> int:
        errors, diverged = table["error"].to_pylist(), table["diverged"].to_pylist()
        return sum(e is not None or bool(d) for e, d in zip(errors, diverged, strict=True))


def run_impact_sweep(spec: ImpactSweepSpec, description: Mapping[str, Any], out: str | Path, *, workers: int = 1,
                     progress: bool = False) -> tuple[Path, list[dict[str, Any]]]:
    """Run (or resume) every case of ``spec`` on the head–neck chain ``description`` into the Parquet file ``out``,
    one record per case. Returns the path and the records (in case order; a column a case lacks, e.g. the outputs of
    one that could not start, is None).

    Parameters
    ----------
    spec, description, out
        The sweep, the chain description it varies, the results file.
    workers : int
        Worker processes the chunks are shared out to (at most one per chunk); 1 (the default) runs them in this
        process, one after another. Each chunk's cases step on the native threads the workers leave (the sweep's
        ``threads``, else the cores over the workers). The records do not depend on it.
    progress : bool
        Show progress on stderr: the pulse rows of the chunk being run (``workers`` 1), else the cases done.

    Raises
    ------
    InputError
        Before any case runs, if a case's description is bad (an element the description does not have, a curve
        the scaling breaks); if ``out`` holds another sweep's results.
    """
    for case in spec.cases:
        case_description(description, spec, case)  # bad input (an unknown element) stops the sweep
    if workers > 1:
        done = run_cases(ImpactSweep(spec, description), out, workers=workers, progress=progress)
        return done.path, pq.read_table(done.path).to_pylist()
    longest = max(len(case_pulse(spec, c).t) for c in spec.cases)
    bar = progress_bar(longest, f"impact sweep ({len(spec.cases)} cases)") if progress else contextlib.nullcontext()
    with bar as rows:
        done = run_cases(ImpactSweep(spec, description, rows), out, workers=1, progress=False)
    return done.path, pq.read_table(done.path).to_pylist()
