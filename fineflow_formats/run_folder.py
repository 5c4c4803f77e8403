"""A run folder's JSON files (docs/formats.md, "Run folder"): run.json (provenance and cost),
case.json (the canonical case), metrics.json (`fineflow metrics`) and, of an unfinished run,
checkpoint.json (where it stands: `read_checkpoint_summary`). The core writes them for
its runs; in Python, the YADE runner writes run.json and the pipeline writes its study record
(RUNS/studies/<study>.json) in the same style, through `write_json`; everything reads them
through `read_json`."""
from __future__ import annotations

import json
import os
from pathlib import Path

RUN_JSON, CASE_JSON, METRICS_JSON, CHECKPOINT_JSON = "run.json", "case.json", "metrics.json", "checkpoint.json"
# the two solvers' checkpoint formats (docs/formats.md, "Checkpoint" and "YADE checkpoints")
CHECKPOINT_SOLVERS = {"fineflow-checkpoint": "core", "fineflow-yade-checkpoint": "yade"}


class RunFolderError(ValueError):
    """A run folder's JSON file that cannot be read or is not what it should hold."""


def read_json(path, required: bool = True, what: str = ""):
    """The JSON document in `path`. Required: a missing or unreadable file, or one that is not
    JSON, is a RunFolderError naming the file (and `what` it is: "the kept run"); else None."""
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except OSError as e:
        if not required:
            return None
        raise RunFolderError(f"{path}: cannot read{' ' + what if what else ''}: {e.strerror}") from None
    except ValueError as e:
        if not required:
            return None
        raise RunFolderError(f"{path}: not valid JSON ({e})") from None


def write_json(path, data) -> None:
    """Writes `data` to `path` atomically (a partial file renamed over it), indented and with
    sorted keys, as core/io/provenance.cpp writes run.json; makes the folder if need be."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(path.name + ".partial")
    with open(partial, "w") as f:
        json.dump(data, f, indent=2, sort_keys=True)
        f.write("\n")
    os.replace(partial, path)


def read_run(run_dir, required: bool = True, what: str = ""):
    """run.json of a run folder (see read_json)."""
    return read_json(Path(run_dir) / RUN_JSON, required, what)


def read_metrics(run_dir, required: bool = True, what: str = ""):
    """metrics.json of a run folder (see read_json)."""
    return read_json(Path(run_dir) / METRICS_JSON, required, what)


def metric_values(doc: dict, path) -> dict:
    """metrics.json's metrics by (name, stage): (value, unit, note); `path` names the file in
    the error when $.metrics is not a list of objects with name, stage and value."""
    try:
        return {(m["name"], m["stage"]): (m["value"], m.get("unit", ""), m.get("note")) for m in doc["metrics"]}
    except (KeyError, TypeError, AttributeError):
        raise RunFolderError(f"{path}: $.metrics must list objects with name, stage and value") from None


def read_checkpoint_summary(run_dir):
    """Where the run in `run_dir` stands by its checkpoint.json, the core's or YADE's: {"solver",
    "case_id", "code_version", "step"}; None when there is no checkpoint. The core's keeps its code
    version in $.record (run.json's data when it was written) and its step in $.engine.steps,
    YADE's both at the top. A file that is not JSON or not one of the two formats is a
    RunFolderError naming it and the field."""
    path = Path(run_dir) / CHECKPOINT_JSON
    if not path.exists():
        return None
    doc = read_json(path, what="the checkpoint")
    solver = CHECKPOINT_SOLVERS.get(doc.get("format")) if isinstance(doc, dict) else None
    if solver is None:
        raise RunFolderError(f"{path}: $.format must be one of {', '.join(map(repr, CHECKPOINT_SOLVERS))}")
    if solver == "core":
        version = (doc.get("record") or {}).get("code_version") if isinstance(doc.get("record"), dict) else None
        step = (doc.get("engine") or {}).get("steps") if isinstance(doc.get("engine"), dict) else None
        fields = ("$.case_id", "$.record.code_version", "$.engine.steps")
    else:
        version, step = doc.get("code_version"), doc.get("step")
        fields = ("$.case_id", "$.code_version", "$.step")
    for name, value, kind in zip(fields, (doc.get("case_id"), version, step), (str, str, int)):
        if not isinstance(value, kind) or isinstance(value, bool):
            raise RunFolderError(f"{path}: {name} must be a {'string' if kind is str else 'whole number'}, is {value!r}")
    return {"solver": solver, "case_id": doc["case_id"], "code_version": version, "step": step}
