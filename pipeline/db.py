"""Reading the results database (results_db/schema.sql). results_db is the one writer
(`fineflow db ingest`); the pipeline only reads, through these helpers."""
from __future__ import annotations

import json
import sqlite3
from dataclasses import dataclass, field
from pathlib import Path

from .sweeps import sweep_of_canonical


def connect(path: Path) -> sqlite3.Connection:
    """A read-only connection; a missing file is an error (never created here)."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such results database")
    con = sqlite3.connect(f"file:{path.resolve()}?mode=ro", uri=True, timeout=30)
    con.row_factory = sqlite3.Row
    return con


def has_completed_run(path: Path, case_id: str, solver: str, code_version: str) -> bool:
    if not Path(path).exists():
        return False
    with connect(path) as con:
        row = con.execute(
            "SELECT 1 FROM runs r JOIN code_versions v ON v.id = r.code_version_id "
            "WHERE r.case_id = ? AND r.solver = ? AND v.code_version = ? AND r.status = 'completed' "
            "AND r.metrics_digest IS NOT NULL LIMIT 1", (case_id, solver, code_version)).fetchone()
    return row is not None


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
    compiler: str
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
    studies: list[str] = field(default_factory=list)
    metrics: dict = field(default_factory=dict)  # (name, stage) -> (value, unit, note)

    def value(self, name: str, stage: str):
        hit = self.metrics.get((name, stage))
        return None if hit is None else hit[0]


def load_runs(path: Path, study: str | None = None, solver: str | None = None,
              code_version: str | None = None, status: str | None = None) -> list[Run]:
    """Runs with their case, code version, studies and metrics, oldest first."""
    where, args = [], []
    if study is not None:
        where.append("r.case_id IN (SELECT sc.case_id FROM study_cases sc JOIN studies s ON s.id = sc.study_id "
                     "WHERE s.name = ?)")
        args.append(study)
    if solver is not None:
        where.append("r.solver = ?")
        args.append(solver)
    if code_version is not None:
        where.append("v.code_version = ?")
        args.append(code_version)
    if status is not None:
        where.append("r.status = ?")
        args.append(status)
    sql = ("SELECT r.*, c.case_type, c.name AS case_name, c.seed, c.scale, c.fine_fraction, c.z0, c.canonical, "
           "v.code_version, v.commit_sha, v.dirty, v.build_type, v.compiler FROM runs r "
           "JOIN cases c ON c.case_id = r.case_id JOIN code_versions v ON v.id = r.code_version_id"
           + (" WHERE " + " AND ".join(where) if where else "") + " ORDER BY r.started, r.id")
    with connect(path) as con:
        runs = {}
        for row in con.execute(sql, args):
            canonical = json.loads(row["canonical"])
            runs[row["id"]] = Run(
                run_id=row["id"], case_id=row["case_id"], case_type=row["case_type"], case_name=row["case_name"],
                seed=row["seed"], scale=row["scale"], fine_fraction=row["fine_fraction"], z0=row["z0"],
                canonical=canonical, sweep=sweep_of_canonical(canonical), solver=row["solver"],
                solver_version=row["solver_version"], code_version=row["code_version"], commit=row["commit_sha"],
                dirty=bool(row["dirty"]), build_type=row["build_type"], compiler=row["compiler"], host=row["host"],
                threads=row["threads"], started=row["started"], ended=row["ended"],
                wall_seconds=row["wall_seconds"], steps=row["steps"], particles=row["particles"],
                particle_steps_per_second=row["particle_steps_per_second"], status=row["status"],
                error=row["error"], run_dir=row["run_dir"])
        if runs:
            marks = ",".join("?" * len(runs))
            for row in con.execute(f"SELECT run_id, name, stage, value, unit, note FROM metrics WHERE run_id IN ({marks})",
                                   list(runs)):
                runs[row["run_id"]].metrics[(row["name"], row["stage"])] = (row["value"], row["unit"], row["note"])
            case_ids = sorted({r.case_id for r in runs.values()})
            marks = ",".join("?" * len(case_ids))
            names: dict[str, list[str]] = {}
            for row in con.execute(f"SELECT sc.case_id, s.name FROM study_cases sc JOIN studies s ON s.id = sc.study_id "
                                   f"WHERE sc.case_id IN ({marks}) ORDER BY s.name", case_ids):
                names.setdefault(row["case_id"], []).append(row["name"])
            for r in runs.values():
                r.studies = names.get(r.case_id, [])
    return list(runs.values())


def latest_per_case(runs: list[Run]) -> list[Run]:
    """The newest run of each (case, solver, code version): repeated runs of one case under one
    version are the same deterministic computation, so one of them speaks for all."""
    best: dict[tuple, Run] = {}
    for r in runs:
        best[(r.case_id, r.solver, r.code_version)] = r  # runs are oldest first
    return list(best.values())


def load_series(path: Path, run_id: int, name: str, stage: str) -> tuple[list[float], list[float | None]] | None:
    with connect(path) as con:
        row = con.execute("SELECT id FROM series WHERE run_id = ? AND name = ? AND stage = ?",
                          (run_id, name, stage)).fetchone()
        if row is None:
            return None
        points = con.execute("SELECT x, value FROM series_points WHERE series_id = ? ORDER BY idx", (row["id"],)).fetchall()
    return [p["x"] for p in points], [p["value"] for p in points]


def code_version_order(path: Path) -> list[str]:
    """Code versions in the order they first ran."""
    with connect(path) as con:
        rows = con.execute("SELECT v.code_version, MIN(r.started) AS first FROM code_versions v "
                           "JOIN runs r ON r.code_version_id = v.id GROUP BY v.code_version ORDER BY first").fetchall()
    return [r["code_version"] for r in rows]
