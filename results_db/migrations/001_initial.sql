-- Version 1: the first schema. Applied to an empty file (version 0). results_db/schema.sql is
-- the same schema written out whole; a test checks that the migrations end at it.
PRAGMA application_id = 1717986402;  -- 0x66666462 "ffdb": marks the file as a fineflow results database

CREATE TABLE code_versions (
  id INTEGER PRIMARY KEY,
  code_version TEXT NOT NULL,          -- git describe, "-dirty" suffix when dirty
  commit_sha TEXT NOT NULL DEFAULT '', -- '' when unknown
  dirty INTEGER NOT NULL CHECK (dirty IN (0, 1)),
  build_type TEXT NOT NULL DEFAULT '',
  compiler TEXT NOT NULL DEFAULT '',
  UNIQUE (code_version, commit_sha, dirty, build_type, compiler)
);

CREATE TABLE studies (
  id INTEGER PRIMARY KEY,
  name TEXT NOT NULL UNIQUE,
  created TEXT NOT NULL                -- UTC ISO 8601, when first named in an ingest
);

CREATE TABLE cases (
  case_id TEXT PRIMARY KEY,            -- hash of the canonical case (case.json)
  case_type TEXT NOT NULL,
  name TEXT,
  seed INTEGER,
  scale TEXT,                          -- smoke | quick | paper, NULL when the case has none
  fine_fraction REAL,                  -- Psi, NULL when the case has none
  z0 REAL,                             -- vdW cut-off, m; NULL when absent or not one value
  canonical TEXT NOT NULL              -- case.json as ingested (JSON)
);
CREATE INDEX cases_by_type ON cases (case_type);

-- Every scalar of case.json by its dotted path ("materials.steel.z0"); arrays as JSON text.
CREATE TABLE case_parameters (
  case_id TEXT NOT NULL REFERENCES cases (case_id) ON DELETE CASCADE,
  name TEXT NOT NULL,
  value REAL,                          -- numbers and booleans (0/1)
  text TEXT,                           -- strings, arrays (JSON), null -> both NULL
  PRIMARY KEY (case_id, name)
) WITHOUT ROWID;
CREATE INDEX case_parameters_by_name ON case_parameters (name, value);

CREATE TABLE study_cases (
  study_id INTEGER NOT NULL REFERENCES studies (id) ON DELETE CASCADE,
  case_id TEXT NOT NULL REFERENCES cases (case_id) ON DELETE CASCADE,
  PRIMARY KEY (study_id, case_id)
) WITHOUT ROWID;
CREATE INDEX study_cases_by_case ON study_cases (case_id);

-- One row per run folder. A run is identified by (case_id, solver, code_version_id, host,
-- started); re-ingesting it updates the row to the folder's current run.json and metrics.json.
CREATE TABLE runs (
  id INTEGER PRIMARY KEY,
  case_id TEXT NOT NULL REFERENCES cases (case_id),
  solver TEXT NOT NULL CHECK (solver IN ('core', 'yade')),
  solver_version TEXT NOT NULL,
  code_version_id INTEGER NOT NULL REFERENCES code_versions (id),
  host TEXT NOT NULL DEFAULT '',
  threads INTEGER,
  started TEXT NOT NULL,               -- run.json "start", UTC ISO 8601
  ended TEXT,                          -- run.json "end"
  wall_seconds REAL,
  compute_seconds REAL,
  steps INTEGER,
  simulated_time REAL,
  particles INTEGER,
  dt REAL,
  particle_steps_per_second REAL,
  status TEXT NOT NULL CHECK (status IN ('running', 'completed', 'failed')),
  error TEXT,
  stages TEXT,                         -- JSON array of stage names
  run_dir TEXT NOT NULL,               -- absolute path of the folder at the last ingest
  run_json TEXT NOT NULL,              -- run.json as ingested (JSON)
  metrics_code_version TEXT,           -- metrics.json "code_version"; NULL: no metrics.json
  metrics_digest TEXT,                 -- hash of metrics.json's content; NULL: no metrics.json
  ingested TEXT NOT NULL,              -- UTC ISO 8601 of the last ingest that changed the row
  UNIQUE (case_id, solver, code_version_id, host, started)
);
CREATE INDEX runs_by_code_version ON runs (code_version_id);
CREATE INDEX runs_by_status ON runs (status);

CREATE TABLE metrics (
  run_id INTEGER NOT NULL REFERENCES runs (id) ON DELETE CASCADE,
  name TEXT NOT NULL,
  stage TEXT NOT NULL,
  value REAL,                          -- NULL when undefined for the state (see note)
  unit TEXT NOT NULL,
  note TEXT,
  PRIMARY KEY (run_id, name, stage)
) WITHOUT ROWID;
CREATE INDEX metrics_by_name ON metrics (name, stage);

CREATE TABLE series (
  id INTEGER PRIMARY KEY,
  run_id INTEGER NOT NULL REFERENCES runs (id) ON DELETE CASCADE,
  name TEXT NOT NULL,
  stage TEXT NOT NULL,
  x_unit TEXT NOT NULL,
  unit TEXT NOT NULL,
  note TEXT,
  UNIQUE (run_id, name, stage)
);
CREATE INDEX series_by_name ON series (name, stage);

CREATE TABLE series_points (
  series_id INTEGER NOT NULL REFERENCES series (id) ON DELETE CASCADE,
  idx INTEGER NOT NULL,                -- 0-based position in the series
  x REAL NOT NULL,
  value REAL,
  PRIMARY KEY (series_id, idx)
) WITHOUT ROWID;

-- Metrics with their run, case and code version: what most readers want.
CREATE VIEW run_metrics AS
SELECT r.id AS run_id, r.case_id, c.case_type, c.name AS case_name, c.seed, c.scale,
       c.fine_fraction, c.z0, r.solver, r.solver_version, v.code_version, v.commit_sha, v.dirty,
       r.host, r.threads, r.started, r.status, m.name, m.stage, m.value, m.unit, m.note
FROM metrics m
JOIN runs r ON r.id = m.run_id
JOIN cases c ON c.case_id = r.case_id
JOIN code_versions v ON v.id = r.code_version_id;
