"""fineflow_formats/results_db.py (the results database's Python reader) against a database written by `fineflow db ingest`
from run folders made here (FINEFLOW_BINARY, set by ctest, is the command)."""
import json
import os
import pathlib
import sqlite3
import subprocess

import numpy as np
import pytest

from fineflow_formats import results_db as fr

FINEFLOW = os.environ.get("FINEFLOW_BINARY", "")
MIGRATIONS = pathlib.Path(__file__).resolve().parents[2] / "results_db" / "migrations"


def write_run(folder, index, code_version="v1", psi_value=None, status="completed", with_metrics=True):
    folder.mkdir(parents=True)
    case_id = f"{0xca5e0000 + index:016x}"
    case = {"case_type": "spreading" if index < 10 else "repose", "seed": index % 3, "scale": "smoke",
            "fine_fraction": 0.005 * index, "materials": {"steel": {"z0": 7e-10}}, "blade": {"gap": 1.5e-4}}
    run = {"solver": "core", "solver_version": code_version, "code_version": code_version, "dirty": False,
           "host": "h", "threads": 1, "case_id": case_id, "case_type": case["case_type"],
           "start": f"2026-12-13T07:{index:02d}:00Z", "status": status,
           "error": "diverged" if status == "failed" else None}
    (folder / "case.json").write_text(json.dumps(case))
    (folder / "run.json").write_text(json.dumps(run))
    if with_metrics:
        metrics = {"format": "fineflow-metrics", "version": 1, "case_id": case_id,
                   "case_type": case["case_type"], "solver": "core", "code_version": code_version,
                   "metrics": [{"name": "psi", "stage": "final", "unit": "1",
                                "value": psi_value if psi_value is not None else 0.5 + index / 1000},
                               {"name": "projection_index", "stage": "final", "unit": "1", "value": None,
                                "note": "fewer than 3 fines"}],
                   "series": [{"name": "req_histogram", "stage": "deposited", "x_unit": "m", "unit": "1",
                               "x": [1e-6, 2e-6, 3e-6], "value": [index, None, 2 * index]}]}
        (folder / "metrics.json").write_text(json.dumps(metrics))
    return str(folder)


def ingest(db, folders, study=None):
    assert FINEFLOW, "FINEFLOW_BINARY is not set (ctest sets it)"
    args = [FINEFLOW, "db", "ingest", *folders, "--db", str(db)] + (["--study", study] if study else [])
    done = subprocess.run(args, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr


@pytest.fixture(scope="module")
def db(tmp_path_factory):
    root = tmp_path_factory.mktemp("fineflow_results")
    file = root / "results.db"
    ingest(file, [write_run(root / f"r{i}", i) for i in range(1, 5)], study="paper")
    ingest(file, [write_run(root / "v2", 1, code_version="v2", psi_value=0.25)])
    ingest(file, [write_run(root / "repose", 12)], study="paper")
    ingest(file, [write_run(root / "failed", 5, status="failed", with_metrics=False)], study="paper")
    return file


def test_schema_version_matches_the_migrations():
    assert fr.SCHEMA_VERSION == len(sorted(MIGRATIONS.glob("[0-9][0-9][0-9]_*.sql")))


def test_metrics_with_their_case_and_filters(db):
    rows = fr.metrics(db, name="psi", case_type="spreading", code_version="v1")
    assert [r["case_id"] for r in rows] == [f"{0xca5e0000 + i:016x}" for i in range(1, 5)]
    assert [r["value"] for r in rows] == [0.5 + i / 1000 for i in range(1, 5)]  # exact doubles
    assert [r["fine_fraction"] for r in rows] == [0.005 * i for i in range(1, 5)]
    assert {r["z0"] for r in rows} == {7e-10}
    assert {r["unit"] for r in rows} == {"1"}
    newer = fr.metrics(db, name="psi", code_version="v2")
    assert [(r["case_id"], r["value"]) for r in newer] == [(f"{0xca5e0001:016x}", 0.25)]
    assert len(fr.metrics(db, name="psi")) == 6  # 4 + the v2 rerun + repose
    assert len(fr.metrics(db, name="psi", study="paper")) == 6  # the v2 rerun's case is in the study
    assert len(fr.metrics(db, case_type="repose")) == 2
    undefined = fr.metrics(db, name="projection_index", code_version="v1", case_type="spreading")
    assert {r["value"] for r in undefined} == {None}
    assert {r["note"] for r in undefined} == {"fewer than 3 fines"}


def test_parameters_are_joined(db):
    rows = fr.metrics(db, name="psi", code_version="v1", case_type="spreading", parameters=True)
    assert rows[0]["parameters"]["blade.gap"] == 1.5e-4
    assert rows[0]["parameters"]["scale"] == "smoke"
    assert [r["parameters"]["seed"] for r in rows] == [i % 3 for i in range(1, 5)]


def test_columns_feed_numpy(db):
    psi = fr.columns(fr.metrics(db, name="psi", code_version="v1", case_type="spreading"))
    x, y = np.asarray(psi["fine_fraction"]), np.asarray(psi["value"])
    assert np.polyfit(x, y, 1)[0] == pytest.approx(0.2, rel=1e-9)  # y = 0.5 + x / 5 by construction
    pi = np.asarray(fr.columns(fr.metrics(db, name="projection_index"))["value"], dtype=float)
    assert np.isnan(pi).all()
    assert fr.columns([]) == {}


def test_series_points_in_order(db):
    rows = fr.series(db, name="req_histogram", code_version="v1", case_type="spreading")
    assert len(rows) == 4
    assert rows[2]["x"] == [1e-6, 2e-6, 3e-6]
    assert rows[2]["value"] == [3, None, 6]
    assert rows[2]["x_unit"] == "m"


def test_runs_cases_versions(db):
    failed = fr.runs(db, status="failed")
    assert len(failed) == 1 and failed[0]["error"] == "diverged"
    assert len(fr.runs(db)) == 7
    assert len(fr.runs(db, study="paper")) == 7
    assert fr.metrics(db, status=None, code_version="v1", name="psi", case_type="repose")[0]["status"] == "completed"
    assert [c["case_type"] for c in fr.cases(db, study="paper")].count("spreading") == 5
    assert fr.cases(db, case_type="repose")[0]["parameters"]["materials.steel.z0"] == 7e-10
    assert {v["code_version"]: v["runs"] for v in fr.code_versions(db)} == {"v1": 6, "v2": 1}


def test_an_open_connection_can_be_reused_and_is_read_only(db):
    con = fr.connect(db)
    assert len(fr.runs(con)) == 7 and len(fr.metrics(con, name="psi")) == 6
    with pytest.raises(sqlite3.OperationalError):
        con.execute("DELETE FROM runs")
    con.close()
    assert len(fr.runs(db)) == 7  # nothing was deleted
    assert not pathlib.Path(str(db) + "-wal").exists()  # and no -wal is left behind


def test_run_fields(db):
    run = fr.runs(db, code_version="v2")[0]
    assert run["metrics_code_version"] == "v2"
    assert run["run_dir"].endswith("/v2")
    assert fr.runs(db, status="failed")[0]["metrics_code_version"] is None


def test_refusals(tmp_path, db):
    with pytest.raises(fr.ResultsDbError, match="no such database"):
        fr.connect(tmp_path / "missing.db")
    garbage = tmp_path / "garbage.db"
    garbage.write_text("not a database at all, just some text that is long enough" * 3)
    with pytest.raises(fr.ResultsDbError, match="not a readable SQLite database or corrupt"):
        fr.connect(garbage)
    empty = tmp_path / "empty.db"
    empty.touch()
    with pytest.raises(fr.ResultsDbError, match="not a fineflow results database"):
        fr.connect(empty)
    newer = tmp_path / "newer.db"
    newer.write_bytes(pathlib.Path(db).read_bytes())  # the db is checkpointed: its file is whole
    con = sqlite3.connect(newer)
    con.execute("PRAGMA journal_mode = DELETE")
    con.execute(f"PRAGMA user_version = {fr.SCHEMA_VERSION + 1}")
    con.close()
    before = newer.read_bytes()
    with pytest.raises(fr.ResultsDbError, match="is newer than these helpers read"):
        fr.connect(newer)
    assert newer.read_bytes() == before
