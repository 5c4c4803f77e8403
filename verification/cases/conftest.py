"""Shared helpers of the end-to-end case tests: run `fineflow` on smoke-scale cases."""
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

BINARY = os.environ.get("FINEFLOW_BINARY", "build/release/fineflow")
SOURCE = Path(os.environ.get("FINEFLOW_SOURCE_DIR", Path(__file__).resolve().parents[2]))
sys.path.insert(0, str(SOURCE))
from fineflow_formats import run_folder, snapshots  # noqa: E402  (the repository's own readers)


def run(args, check=True, **kw):
    result = subprocess.run([BINARY, *args], capture_output=True, text=True, **kw)
    if check and result.returncode != 0:
        raise AssertionError(f"fineflow {' '.join(args)} failed ({result.returncode}):\n{result.stderr[-3000:]}")
    return result


def write_case(tmp_path, name, document):
    path = Path(tmp_path) / f"{name}.json"
    path.write_text(json.dumps(document))
    return path


def read_snapshot(path):
    """(header, rows) of an interchange snapshot, rows as dicts by column, read by the project's
    one Python snapshot reader (fineflow_formats/snapshots.py)."""
    snapshot = snapshots.read_snapshot(Path(path))
    columns = list(snapshot.data)
    rows = [dict(zip(columns, values)) for values in zip(*(snapshot.data[c].tolist() for c in columns))]
    return snapshot.header, rows


def run_json(folder):
    return run_folder.read_run(folder)


@pytest.fixture(scope="session")
def spreading_case(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("spreading")
    case = write_case(tmp, "spreading", {"case_type": "spreading", "scale": "smoke", "fine_fraction": 0.02,
                                         "seed": 3, "output": {"vtk": False}})
    return tmp, case


@pytest.fixture(scope="session")
def spreading_run(spreading_case):
    tmp, case = spreading_case
    out = tmp / "one_thread"
    run(["run", str(case), "--out", str(out), "--threads", "1"])
    return out
