"""Shared helpers of the end-to-end case tests: run `fineflow` on smoke-scale cases."""
import json
import os
import subprocess
from pathlib import Path

import pytest

BINARY = os.environ.get("FINEFLOW_BINARY", "build/release/fineflow")
SOURCE = Path(os.environ.get("FINEFLOW_SOURCE_DIR", Path(__file__).resolve().parents[2]))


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
    """(header, rows) of an interchange snapshot: rows as dicts of floats (docs/formats.md)."""
    with open(path) as f:
        first = f.readline()
        assert first.startswith("# fineflow-snapshot ")
        header = json.loads(first[len("# fineflow-snapshot "):])
        columns = f.readline().strip().split(",")
        rows = [dict(zip(columns, map(float, line.split(",")))) for line in f if line.strip()]
    return header, rows


def run_json(folder):
    return json.loads((Path(folder) / "run.json").read_text())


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
