"""Runs kept in the repository under data/reference/<set>/<run>/ (run.json, case.json and
metrics.json of a finished run, as `fineflow run` or the YADE runner and `fineflow metrics`
wrote them), read as the database's `Run` objects, so the variant tables, the cross-code
comparison and the report judge kept runs and fresh ones by the same code. The one reader of
that layout (pipeline/paper_scale.py reads the paper-scale and cross-code sets through it);
`keep` is its one writer."""
from __future__ import annotations

import shutil
from pathlib import Path

from fineflow_formats import run_folder

from .db import Run
from .sweeps import sweep_of_canonical

REFERENCE_ROOT = Path(__file__).resolve().parent.parent / "data" / "reference"
KEPT_FILES = (run_folder.RUN_JSON, run_folder.CASE_JSON, run_folder.METRICS_JSON)


def read_run(folder: Path, run_id: int = 0) -> Run:
    """One kept run folder as a `Run` with its metrics (value, unit, note)."""
    folder = Path(folder)
    run, case, metrics = (run_folder.read_json(folder / f, what="the kept run") for f in KEPT_FILES)
    values = run_folder.metric_values(metrics, folder / run_folder.METRICS_JSON)
    z0 = next((m.get("z0") for m in case.get("materials", {}).values() if isinstance(m, dict) and "z0" in m), None)
    return Run(run_id=run_id, case_id=str(run.get("case_id", "")), case_type=str(case.get("case_type", "")),
               case_name=case.get("name"), seed=run.get("seed", case.get("seed")), scale=case.get("scale"),
               fine_fraction=case.get("fine_fraction"), z0=z0, canonical=case, sweep=sweep_of_canonical(case),
               solver=str(run.get("solver", "core")), solver_version=str(run.get("solver_version", "")),
               code_version=str(run.get("code_version", "")), commit=str(run.get("commit", "")),
               dirty=bool(run.get("dirty", False)), build_type=str(run.get("build_type", "")),
               host=str(run.get("host", "")), threads=run.get("threads"), started=str(run.get("start", "")),
               ended=run.get("end"), wall_seconds=run.get("wall_seconds"), steps=run.get("steps"),
               particles=run.get("particles"), particle_steps_per_second=run.get("particle_steps_per_second"),
               status=str(run.get("status", "")), error=run.get("error"), run_dir=str(folder), metrics=values)


def load(directory: Path) -> list[Run]:
    """Every kept run folder directly under `directory` (none if it does not exist), in name
    order; only completed runs."""
    directory = Path(directory)
    if not directory.is_dir():
        return []
    runs = [read_run(p, i) for i, p in enumerate(sorted(q for q in directory.iterdir() if q.is_dir()), start=1)]
    return [r for r in runs if r.status == "completed"]


def keep(run_dir: Path, directory: Path, name: str) -> Path:
    """Copies a finished run's run.json, case.json and metrics.json to directory/name (made or
    replaced): a completed run with metrics only, so a kept set never holds a partial run."""
    run_dir = Path(run_dir)
    missing = [f for f in KEPT_FILES if not (run_dir / f).is_file()]
    if missing:
        raise ValueError(f"{run_dir}: cannot keep it: no {', '.join(missing)}")
    status = run_folder.read_run(run_dir, what="the kept run").get("status")
    if status != "completed":
        raise ValueError(f"{run_dir}: cannot keep it: its run.json status is {status!r}, not 'completed'")
    target = Path(directory) / name
    target.mkdir(parents=True, exist_ok=True)
    for f in KEPT_FILES:
        shutil.copyfile(run_dir / f, target / f)
    return target
