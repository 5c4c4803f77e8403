"""The study's orchestration: failures, resume after an interruption, new code versions.

These tests run the pipeline with a fake solver (fake_fineflow.py): they test the pipeline's
logic, not the physics. `fineflow case` and `fineflow db ingest` are the real ones."""
import json
import os
import signal
import sqlite3
import subprocess
import time
from collections import Counter

from conftest import FAKE, REPO, fake_env, fake_study, runs_logged, state

TAPOFF = [f"tapoff-{p}-smoke-s{s}" for p in ("pda", "pdb", "pdc") for s in (1, 2)]


def db_runs(tmp):
    con = sqlite3.connect(tmp / "study.db")
    rows = con.execute("SELECT c.name, c.seed, r.status, r.error, v.code_version FROM runs r JOIN cases c USING (case_id) "
                       "JOIN code_versions v ON v.id = r.code_version_id").fetchall()
    con.close()
    return rows


def test_a_failed_case_is_recorded_and_the_others_go_on(fineflow, tmp_path):
    done = fake_study(fineflow, tmp_path, "tapoff", 2, report=True, FAKE_FAIL="tapoff-pdb-smoke-s1")
    assert done.returncode == 1, done.stderr
    assert sorted(runs_logged(tmp_path)) == sorted(f"run {c}" for c in TAPOFF)
    jobs = {j["label"]: j for j in state(tmp_path)["jobs"]}
    assert jobs["tapoff-pdb-smoke-s1"]["status"] == "failed"
    assert "fake failure for the test" in jobs["tapoff-pdb-smoke-s1"]["error"]
    assert all(jobs[c]["status"] == "done" for c in TAPOFF if c != "tapoff-pdb-smoke-s1")
    assert "FAILED tapoff-pdb-smoke-s1/core" in done.stderr  # the final summary lists it
    statuses = Counter((name, seed, status) for name, seed, status, _, _ in db_runs(tmp_path))
    assert statuses[("tap-off pdb", 1, "failed")] == 1
    assert sum(n for (_, _, s), n in statuses.items() if s == "completed") == 5
    assert [e for *_, s, e, _ in db_runs(tmp_path) if s == "failed"] == ["fake failure for the test"]
    report = (tmp_path / "report" / "report.md").read_text()
    assert "fake failure for the test" in report

    # the next invocation retries the failed case only (and it now succeeds)
    again = fake_study(fineflow, tmp_path, "tapoff", 2)
    assert again.returncode == 0, again.stderr
    assert Counter(runs_logged(tmp_path))["run tapoff-pdb-smoke-s1"] == 2
    assert len(runs_logged(tmp_path)) == 7


def test_resume_after_an_interruption_runs_only_what_is_left(fineflow, tmp_path):
    args = ["/usr/bin/python3", "-m", "pipeline", "study", "paper", "--scale", "smoke", "--seeds", "2", "--only", "tapoff",
            "--fineflow", FAKE, "--db", tmp_path / "study.db", "--runs", tmp_path / "runs", "--report", tmp_path / "report",
            "--code-version", "fake-v1", "--threads", "1", "--workers", "1", "--progress-seconds", "0.2"]
    env = dict(os.environ, PYTHONPATH=str(REPO), **fake_env(fineflow, tmp_path, FAKE_SLEEP="1.5"))
    child = subprocess.Popen([str(a) for a in args], cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True)
    deadline = time.monotonic() + 60
    while len(runs_logged(tmp_path)) < 3 and time.monotonic() < deadline:  # two done, the third running
        time.sleep(0.05)
    time.sleep(0.3)
    child.send_signal(signal.SIGINT)
    _, err = child.communicate(timeout=60)
    assert child.returncode == 130, err
    assert "resume" in err
    first = runs_logged(tmp_path)
    assert 3 <= len(first) < 6, first
    jobs = {j["label"]: j["status"] for j in state(tmp_path)["jobs"]}
    done_before = [c for c in TAPOFF if jobs[c] == "done"]
    assert len(done_before) >= 2 and jobs[first[-1].split()[1]] == "pending", jobs
    interrupted = first[-1].split()[1]

    # the progress lines name the counts and the running case's progress
    assert "done" in err and "running" in err and "left" in err and "ETA" in err
    assert "tapoff-" in err and "fake" in err  # per-case progress from the child's own progress line

    resumed = fake_study(fineflow, tmp_path, "tapoff", 2)
    assert resumed.returncode == 0, resumed.stderr
    counts = Counter(line.split()[1] for line in runs_logged(tmp_path))
    for c in done_before:
        assert counts[c] == 1, f"{c} was complete and must not run again"
    assert counts[interrupted] == 2, "the interrupted case runs again"
    assert set(counts) == set(TAPOFF)
    assert all(j["status"] in ("done", "reused") for j in state(tmp_path)["jobs"])

    # nothing is left: a third invocation runs nothing
    n = len(runs_logged(tmp_path))
    third = fake_study(fineflow, tmp_path, "tapoff", 2)
    assert third.returncode == 0 and len(runs_logged(tmp_path)) == n
    assert "0 ran, 6 already complete, 0 failed" in third.stderr


def test_a_new_code_version_runs_every_case_again_and_keeps_the_old_runs(fineflow, tmp_path):
    assert fake_study(fineflow, tmp_path, "escape,tapoff", 1).returncode == 0
    assert len(runs_logged(tmp_path)) == 4
    assert fake_study(fineflow, tmp_path, "escape,tapoff", 1, version="fake-v2").returncode == 0
    assert len(runs_logged(tmp_path)) == 8
    versions = Counter(v for *_, v in db_runs(tmp_path))
    assert versions == {"fake-v1": 4, "fake-v2": 4}, "the replaced folders were ingested before, so drift has both"


def test_a_stale_binary_is_named(fineflow, tmp_path):
    """The solver writes another code version than the pipeline expects: the user is told."""
    env = fake_env(fineflow, tmp_path, "fake-old")
    from conftest import pipeline
    done = pipeline(["study", "paper", "--scale", "smoke", "--seeds", "1", "--only", "escape", "--fineflow", FAKE,
                     "--db", tmp_path / "study.db", "--runs", tmp_path / "runs", "--report", tmp_path / "report",
                     "--code-version", "fake-new", "--threads", "1"], cwd=REPO, env=env)
    assert "rebuild" in done.stderr


def test_failed_metrics_keep_the_run_and_resume_computes_them_without_running_again(fineflow, tmp_path):
    first = fake_study(fineflow, tmp_path, "escape,tapoff", 1, FAKE_FAIL_METRICS="1")
    assert first.returncode == 1
    assert all(j["status"] == "failed" and "metrics" in j["error"] for j in state(tmp_path)["jobs"])
    assert [s for _, _, s, _, _ in db_runs(tmp_path)] == ["completed"] * 4, "the runs are in the database"
    con = sqlite3.connect(tmp_path / "study.db")
    assert con.execute("SELECT count(*) FROM metrics").fetchone()[0] == 0
    con.close()
    second = fake_study(fineflow, tmp_path, "escape,tapoff", 1)
    assert second.returncode == 0, second.stderr
    assert len(runs_logged(tmp_path)) == 4, "no case ran twice"
    con = sqlite3.connect(tmp_path / "study.db")
    assert con.execute("SELECT count(DISTINCT run_id) FROM metrics").fetchone()[0] == 4
    assert con.execute("SELECT count(*) FROM runs").fetchone()[0] == 4
    con.close()
