"""Reading the results database through results_db's Python read helpers
(fineflow_formats/results_db.py). results_db is the one writer (`fineflow db ingest`);
the pipeline only reads. This module turns the helpers' rows into `Run` objects with their
metrics, canonical case and sweep."""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from fineflow_formats import results_db as fr

from .solvers import same_code_version
from .sweeps import sweep_of_canonical

ResultsDbError = fr.ResultsDbError


def completed_cases(path: Path, solver: str, code_version: str) -> set[str]:
    """Case ids with a completed run of `solver` under `code_version` that has metrics."""
    if not Path(path).exists():
        return set()
    rows = fr.metrics(path, solver=solver, status="completed")
    return {r["case_id"] for r in rows if same_code_version(code_version, r["code_version"])}


@dataclass
class Run:
    run_id: int
    case_id: str
    case_type: str
    case_name: str | None
    seed: int | None
    scale: str | None
    fine_fraction: float | None
    z0: float | None
    canonical: dict
    sweep: str | None
    solver: str
    solver_version: str
    code_version: str
    commit: str
    dirty: bool
    build_type: str
    host: str
    threads: int | None
    started: str
    ended: str | None
    wall_seconds: float | None
    steps: int | None
    particles: int | None
    particle_steps_per_second: float | None
    status: str
    error: str | None
    run_dir: str
    metrics: dict = field(default_factory=dict)  # (name, stage) -> (value, unit, note)

    def value(self, name: str, stage: str):
        hit = self.metrics.get((name, stage))
        return None if hit is None else hit[0]


def _run_dirs(path: Path) -> dict[int, str]:
    # the read helpers do not return runs.run_dir; the figures' views need the folder's snapshots
    con = fr.connect(path)
    try:
        return {row["id"]: row["run_dir"] for row in con.execute("SELECT id, run_dir FROM runs")}
    finally:
        con.close()


def load_runs(path: Path, study: str | None = None, solver: str | None = None,
              code_version: str | None = None, status: str | None = None) -> list[Run]:
    """Runs with their case, code version and metrics, oldest first."""
    rows = fr.runs(path, study=study, solver=solver, code_version=code_version, status=status)
    if not rows:
        return []
    canonical = {c["case_id"]: json.loads(c["canonical"]) for c in fr.cases(path, study=study)}
    dirs = _run_dirs(path)
    runs: dict[int, Run] = {}
    for row in rows:
        canon = canonical[row["case_id"]]
        runs[row["run_id"]] = Run(
            run_id=row["run_id"], case_id=row["case_id"], case_type=row["case_type"], case_name=row["case_name"],
            seed=row["seed"], scale=row["scale"], fine_fraction=row["fine_fraction"], z0=row["z0"], canonical=canon,
            sweep=sweep_of_canonical(canon), solver=row["solver"], solver_version=row["solver_version"],
            code_version=row["code_version"], commit=row["commit_sha"], dirty=bool(row["dirty"]),
            build_type=row["build_type"], host=row["host"], threads=row["threads"], started=row["started"],
            ended=row["ended"], wall_seconds=row["wall_seconds"], steps=row["steps"], particles=row["particles"],
            particle_steps_per_second=row["particle_steps_per_second"], status=row["status"], error=row["error"],
            run_dir=dirs.get(row["run_id"], ""))
    for m in fr.metrics(path, study=study, solver=solver, code_version=code_version, status=status):
        run = runs.get(m["run_id"])
        if run is not None:
            run.metrics[(m["name"], m["stage"])] = (m["value"], m["unit"], m["note"])
    return list(runs.values())


def load_series(path: Path, name: str, stage: str) -> dict[int, tuple[list[float], list[float | None]]]:
    """One series of every completed run: run_id -> (x, values)."""
    return {row["run_id"]: (row["x"], row["value"]) for row in fr.series(path, name=name, stage=stage)}


def code_version_order(path: Path) -> list[str]:
    """Code versions in the order they entered the database."""
    out = []
    for v in fr.code_versions(path):
        if v["runs"] and v["code_version"] not in out:
            out.append(v["code_version"])
    return out
