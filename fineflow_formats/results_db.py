"""Read helpers for the fineflow results database (docs/formats.md, "Results database").

`fineflow db ingest` is the one writer; this module only reads, with the standard library's
sqlite3, through a connection that refuses writes (PRAGMA query_only). Every query returns a
list of dicts (one per row); `columns(rows)` turns them into one list per key, ready for
numpy.asarray.

    from fineflow_formats import results_db as fr
    rows = fr.metrics("results.db", name="psi", case_type="spreading", study="paper")
    psi = fr.columns(rows)          # psi["fine_fraction"], psi["value"], psi["seed"], ...
"""
import os
import pathlib
import sqlite3

SCHEMA_VERSION = 1  # the schema these helpers read; results_db/migrations/ has as many files
APPLICATION_ID = 0x66666462  # "ffdb", set by migration 001


class ResultsDbError(Exception):
    """The file is not a fineflow results database this module can read."""


def connect(path):
    """Opens `path` read-only after checking it is a fineflow database at SCHEMA_VERSION."""
    file = pathlib.Path(path)
    if not file.is_file():
        raise ResultsDbError(f"{path}: no such database")
    # Writes are refused by query_only; a writable file is opened read-write all the same, since
    # only such a connection removes a WAL database's -wal and -shm files when it closes.
    mode = "rw" if os.access(file, os.W_OK) else "ro"
    con = sqlite3.connect(file.resolve().as_uri() + "?mode=" + mode, uri=True)
    con.row_factory = sqlite3.Row
    try:
        con.execute("PRAGMA query_only = ON")
        version = con.execute("PRAGMA user_version").fetchone()[0]
        application_id = con.execute("PRAGMA application_id").fetchone()[0]
    except sqlite3.DatabaseError as e:
        con.close()
        raise ResultsDbError(f"{path}: not a readable SQLite database or corrupt ({e})") from None
    problem = None
    if version > SCHEMA_VERSION:
        problem = f"schema version {version} is newer than these helpers read ({SCHEMA_VERSION}): update fineflow"
    elif version == 0 or application_id != APPLICATION_ID:
        problem = "not a fineflow results database (no fineflow schema in it)"
    elif version < SCHEMA_VERSION:
        problem = (f"schema version {version} is older than these helpers read ({SCHEMA_VERSION}): "
                   f"run `fineflow db migrate --db {path}`")
    if problem:
        con.close()
        raise ResultsDbError(f"{path}: {problem}")
    return con


class _Connection:
    """`db` as a path (opened and closed here) or an open connection (left open)."""

    def __init__(self, db):
        self.own = not isinstance(db, sqlite3.Connection)
        self.con = connect(db) if self.own else db

    def __enter__(self):
        return self.con

    def __exit__(self, *exc):
        if self.own:
            self.con.close()


def _filters(case_type=None, code_version=None, solver=None, study=None, status=None):
    """WHERE clauses over runs r, cases c and code_versions v, with their parameters."""
    clauses, args = [], []
    for column, value in (("c.case_type", case_type), ("v.code_version", code_version),
                          ("r.solver", solver), ("r.status", status)):
        if value is not None:
            clauses.append(f"{column} = ?")
            args.append(value)
    if study is not None:
        clauses.append("r.case_id IN (SELECT m.case_id FROM study_cases m JOIN studies s "
                       "ON s.id = m.study_id WHERE s.name = ?)")
        args.append(study)
    return clauses, args


_RUN_COLUMNS = """r.id AS run_id, r.case_id, c.case_type, c.name AS case_name, c.seed, c.scale,
    c.fine_fraction, c.z0, r.solver, r.solver_version, v.code_version, v.commit_sha, v.dirty,
    v.build_type, r.host, r.threads, r.started, r.ended, r.wall_seconds, r.steps, r.particles,
    r.particle_steps_per_second, r.status, r.error, r.run_dir, r.metrics_code_version"""
_RUN_JOINS = "JOIN cases c ON c.case_id = r.case_id JOIN code_versions v ON v.id = r.code_version_id"


def _query(con, sql, clauses, args, order):
    where = (" WHERE " + " AND ".join(clauses)) if clauses else ""
    return [dict(row) for row in con.execute(sql + where + " ORDER BY " + order, args)]


def _attach_parameters(con, rows):
    """Adds to each row the dict of its case's parameters (dotted path -> value)."""
    wanted = sorted({row["case_id"] for row in rows})
    by_case = {case_id: {} for case_id in wanted}
    for start in range(0, len(wanted), 500):  # stay under SQLite's parameter limit
        chunk = wanted[start:start + 500]
        marks = ",".join("?" * len(chunk))
        for p in con.execute(f"SELECT case_id, name, value, text FROM case_parameters "
                             f"WHERE case_id IN ({marks})", chunk):
            by_case[p["case_id"]][p["name"]] = p["value"] if p["text"] is None else p["text"]
    for row in rows:
        row["parameters"] = by_case[row["case_id"]]
    return rows


def runs(db, case_type=None, code_version=None, solver=None, study=None, status=None, parameters=False):
    """Runs with their case and code version, oldest first."""
    with _Connection(db) as con:
        clauses, args = _filters(case_type, code_version, solver, study, status)
        rows = _query(con, f"SELECT {_RUN_COLUMNS} FROM runs r {_RUN_JOINS}", clauses, args, "r.started, r.id")
        return _attach_parameters(con, rows) if parameters else rows


def _match_name_stage(clauses, args, table, name, stage):
    """The name and stage filters that metrics and series share, on table alias `table`."""
    for column, value in (("name", name), ("stage", stage)):
        if value is not None:
            clauses.append(f"{table}.{column} = ?")
            args.append(value)


def metrics(db, name=None, stage=None, case_type=None, code_version=None, solver=None, study=None,
            status="completed", parameters=False):
    """One row per metric of each matching run: the run's fields, its case's (fine_fraction,
    z0, seed, scale, ...) and name, stage, value (None when undefined; see note), unit.
    status=None includes runs of every status. parameters=True adds every case parameter."""
    with _Connection(db) as con:
        clauses, args = _filters(case_type, code_version, solver, study, status)
        _match_name_stage(clauses, args, "m", name, stage)
        rows = _query(con, f"SELECT {_RUN_COLUMNS}, m.name, m.stage, m.value, m.unit, m.note "
                           f"FROM metrics m JOIN runs r ON r.id = m.run_id {_RUN_JOINS}",
                      clauses, args, "m.name, m.stage, c.case_id, r.started, r.id")
        return _attach_parameters(con, rows) if parameters else rows


def series(db, name=None, stage=None, case_type=None, code_version=None, solver=None, study=None,
           status="completed", parameters=False):
    """One row per series of each matching run, with its points as lists `x` and `value`
    (None where a value is undefined), in order."""
    with _Connection(db) as con:
        clauses, args = _filters(case_type, code_version, solver, study, status)
        _match_name_stage(clauses, args, "s", name, stage)
        rows = _query(con, f"SELECT {_RUN_COLUMNS}, s.id AS series_id, s.name, s.stage, s.x_unit, "
                           f"s.unit, s.note FROM series s JOIN runs r ON r.id = s.run_id {_RUN_JOINS}",
                      clauses, args, "s.name, s.stage, c.case_id, r.started, r.id")
        for row in rows:
            points = con.execute("SELECT x, value FROM series_points WHERE series_id = ? ORDER BY idx",
                                 (row.pop("series_id"),)).fetchall()
            row["x"] = [p["x"] for p in points]
            row["value"] = [p["value"] for p in points]
        return _attach_parameters(con, rows) if parameters else rows


def cases(db, case_type=None, study=None):
    """Cases with their parameters (dict) and canonical case (JSON text)."""
    with _Connection(db) as con:
        clauses, args = [], []
        if case_type is not None:
            clauses.append("c.case_type = ?")
            args.append(case_type)
        if study is not None:
            clauses.append("c.case_id IN (SELECT m.case_id FROM study_cases m JOIN studies s "
                           "ON s.id = m.study_id WHERE s.name = ?)")
            args.append(study)
        rows = _query(con, "SELECT c.* FROM cases c", clauses, args, "c.case_id")
        return _attach_parameters(con, rows)


def code_versions(db):
    """Every code version that ran something, with its number of runs."""
    with _Connection(db) as con:
        return [dict(row) for row in con.execute(
            "SELECT v.*, (SELECT count(*) FROM runs r WHERE r.code_version_id = v.id) AS runs "
            "FROM code_versions v ORDER BY v.id")]


def columns(rows):
    """[{k: v, ...}, ...] -> {k: [v, ...]}: one list per key, in row order (numpy-friendly;
    numpy.asarray(col, dtype=float) turns None into nan)."""
    keys = list(rows[0]) if rows else []
    return {k: [row.get(k) for row in rows] for k in keys}
