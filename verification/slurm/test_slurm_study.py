"""`python3 -m pipeline study --executor slurm` against a real Slurm (the `slurm` fixture).

- The orchestration, through the fake solver (verification/pipeline/fake_fineflow.py: the real
  `fineflow case` and `db`, a fake `run` that takes FAKE_SLEEP seconds): the submitting process
  is killed mid-study and the same command re-attaches; a task cancelled with scancel is
  recorded as failed (Slurm state, exit code, log) and submitted again only on request; the
  database equals the one the local executor writes for the same study.
- The real chain: the smoke escape and tap-off sweeps run by the real `fineflow run` and
  `fineflow metrics` on the cluster give the local run's database, although one tap-off task
  was requeued mid-run (as a preempted one is) and resumed from its checkpoint."""
import json
import os
import signal
import sqlite3
import subprocess
import time
from collections import Counter
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
FAKE = REPO / "verification" / "pipeline" / "fake_fineflow.py"
PIN = ("--code-version", "fake-v1")  # the version the fake solver writes (FAKE_CODE_VERSION)
TAPOFF = [f"tapoff-{p}-smoke-s{s}" for p in ("pda", "pdb", "pdc") for s in (1, 2)]


@pytest.fixture(scope="module")
def fineflow() -> Path:
    path = Path(os.environ.get("FINEFLOW_BINARY", REPO / "build" / "release" / "fineflow"))
    if not path.exists():
        pytest.fail(f"{path}: no fineflow binary (build it, or set FINEFLOW_BINARY)")
    return path


def study_argv(tmp: Path, binary: Path, only: str, seeds: int, executor: str = "slurm", name: str = "", extra=()):
    argv = ["/usr/bin/python3", "-m", "pipeline", "study", "paper", "--scale", "smoke", "--seeds", str(seeds),
            "--only", only, "--fineflow", str(binary), "--db", str(tmp / f"{name}{executor}.db"),
            "--runs", str(tmp / f"{name}{executor}-runs"), "--no-report", "--progress-seconds", "2",
            "--executor", executor]
    if executor == "slurm":
        argv += ["--poll-seconds", "0.5"]
    else:
        argv += ["--workers", "2", "--threads", "1"]
    return argv + [str(a) for a in extra]


def environment(slurm, **extra) -> dict:
    env = dict(os.environ, PYTHONPATH=str(REPO), OMP_NUM_THREADS="1", **slurm.env())
    env.update({k: str(v) for k, v in extra.items()})
    return env


def fake_env(slurm, fineflow: Path, tmp: Path, **extra) -> dict:
    return environment(slurm, FAKE_REAL_FINEFLOW=fineflow, FAKE_CODE_VERSION="fake-v1", FAKE_LOG=tmp / "fake.log",
                       **extra)


def run(argv, env, timeout=300) -> subprocess.CompletedProcess:
    return subprocess.run(argv, cwd=REPO, env=env, capture_output=True, text=True, timeout=timeout)


def record(tmp: Path, executor: str = "slurm", name: str = "") -> dict:
    path = tmp / f"{name}{executor}-runs" / "studies" / "paper-smoke.json"
    return json.loads(path.read_text()) if path.exists() else {"jobs": [], "submissions": []}


def wait_for(condition, what: str, timeout: float = 120):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(0.2)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def by_key_of(state: dict) -> dict:
    return {f"{j['label']}/{j['solver']}": j for j in state["jobs"]}


def fake_runs(tmp: Path) -> Counter:
    log = tmp / "fake.log"
    return Counter(log.read_text().split("\n")[:-1]) if log.exists() else Counter()


def database(path: Path) -> dict:
    """What two runs of one study must share: cases, runs (case, solver, status) and metrics."""
    con = sqlite3.connect(path)
    try:
        return {"cases": sorted(con.execute("SELECT case_id, canonical FROM cases")),
                "runs": sorted(con.execute("SELECT case_id, solver, status, steps FROM runs")),
                "metrics": sorted(con.execute("SELECT r.case_id, r.solver, m.name, m.stage, m.value "
                                              "FROM metrics m JOIN runs r ON r.id = m.run_id"))}
    finally:
        con.close()


def test_killed_submitter_resumes_and_a_cancelled_job_is_failed_then_rerun(slurm, fineflow, tmp_path):
    # two cpus per run: on this 2-core node the six runs go one after the other, so the study
    # is still under way when the second invocation has started
    argv = study_argv(tmp_path, FAKE, "tapoff", 2, extra=PIN + ("--cpus-per-task", "2"))
    env = fake_env(slurm, fineflow, tmp_path, FAKE_SLEEP="6")
    t0 = time.monotonic()

    # 1. the submitting process is killed (SIGKILL: no chance to clean up) once one run is done
    first = subprocess.Popen(argv, cwd=REPO, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wait_for(lambda: any(j["status"] == "done" for j in record(tmp_path)["jobs"]), "a first run done")
    first.send_signal(signal.SIGKILL)
    first.wait()
    jobs = record(tmp_path)["jobs"]
    assert all(j["slurm"]["job_id"] for j in jobs), "every job's Slurm id is recorded once submitted"
    assert any(j["status"] != "done" for j in jobs), "killed mid-study"
    t_killed = time.monotonic() - t0

    # 2. the same command re-attaches; one task still running is cancelled with scancel
    second = subprocess.Popen(argv, cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # a job Slurm calls running may not have started its script yet: cancel one whose log shows
    # the script began, so its log holds the script's line
    def started(j):
        log = j.get("slurm", {}).get("log")
        return j["status"] == "running" and log and Path(log).exists() and "slurm_job:" in Path(log).read_text()
    victim = wait_for(lambda: record(tmp_path).get("submitter", {}).get("pid") == second.pid and next(
        (j for j in record(tmp_path)["jobs"] if started(j)), None), "a running job to cancel")
    slurm.command("scancel", victim["slurm"]["job_id"])
    out, err = second.communicate(timeout=180)
    assert second.returncode == 1, err
    t_second = time.monotonic() - t0
    state = record(tmp_path)
    cancelled = by_key_of(state)[f"{victim['label']}/core"]
    assert cancelled["status"] == "failed"
    assert cancelled["slurm"]["state"] == "CANCELLED"
    assert cancelled["slurm"]["exit_code"], "the exit code is recorded"
    log = Path(cancelled["slurm"]["log"])
    assert log.exists() and "slurm_job:" in log.read_text(), "the task's Slurm log is recorded"
    assert "CANCELLED" in cancelled["error"] and str(log) in cancelled["error"]
    assert f"FAILED {victim['label']}/core" in err
    # those that ended while no one watched are ingested as complete ("reused"), the others "done"
    assert Counter(j["status"] for j in state["jobs"])["failed"] == 1, err
    assert all(j["status"] in ("done", "reused") for j in state["jobs"] if j is not cancelled), err
    assert len(state["submissions"]) == 1, "the second invocation re-attached: it submitted nothing"
    # the cancelled task may be cancelled before its solver logs a start: 5 or 6 cases ran, each once
    runs = fake_runs(tmp_path)
    assert all(n == 1 for n in runs.values()) and len(runs) in (5, 6), f"no case ran twice: {runs}"

    # 3. --skip-failed leaves it failed and submits nothing
    skipped = run(argv + ["--skip-failed"], env)
    assert skipped.returncode == 1, skipped.stderr
    assert len(record(tmp_path)["submissions"]) == 1
    assert "not retried" in by_key_of(record(tmp_path))[f"{victim['label']}/core"]["error"]

    # 4. run again: only the cancelled case is submitted, and the study completes
    again = run(argv, env)
    assert again.returncode == 0, again.stderr
    state = record(tmp_path)
    assert [s["tasks"] for s in state["submissions"]][1:] == [[f"{victim['label']}/core"]]
    assert all(j["status"] in ("done", "reused") for j in state["jobs"])
    assert by_key_of(state)[f"{victim['label']}/core"]["status"] == "done"
    # the rerun adds exactly one run of the cancelled case to what had run before
    assert fake_runs(tmp_path) == runs + Counter({f"run {victim['label']}": 1})
    assert set(fake_runs(tmp_path)) == {f"run {c}" for c in TAPOFF}
    t_done = time.monotonic() - t0

    # 5. the local executor's database for the same study is the same
    local = run(study_argv(tmp_path, FAKE, "tapoff", 2, executor="local", extra=PIN), fake_env(slurm, fineflow, tmp_path))
    assert local.returncode == 0, local.stderr
    slurm_db, local_db = database(tmp_path / "slurm.db"), database(tmp_path / "local.db")
    assert len(slurm_db["cases"]) == 6 and len(slurm_db["runs"]) == 6 and len(slurm_db["metrics"]) > 6 * 5
    assert slurm_db == local_db
    print(f"\nslurm fake study: killed at {t_killed:.1f} s, re-attached run ended at {t_second:.1f} s, "
          f"rerun done at {t_done:.1f} s")


def test_real_runs_on_the_cluster_resume_a_requeued_job_and_give_the_local_database(slurm, fineflow, tmp_path):
    """The smoke escape and tap-off sweeps (one seed), run by the real solver on the cluster;
    one tap-off job is requeued mid-run, as a preempted job is, once it has a checkpoint."""
    env = environment(slurm)
    t0 = time.monotonic()
    argv = study_argv(tmp_path, fineflow, "escape,tapoff", 1, extra=("--checkpoint-interval", "0.2"))
    study = subprocess.Popen(argv, cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)

    def running_with_checkpoint():
        for j in record(tmp_path)["jobs"]:
            if j["status"] == "running" and j["label"].startswith("tapoff") and \
                    (Path(j["run_dir"]) / "checkpoint.json").exists():
                return j
        return None
    victim = wait_for(running_with_checkpoint, "a running tap-off job with a checkpoint", timeout=300)
    job_id = victim["slurm"]["job_id"]
    slurm.command("scontrol", "requeue", job_id)
    # a requeued job waits two minutes before it is eligible again: let it go now
    wait_for(lambda: slurm.command("scontrol", "update", f"JobId={job_id}", "StartTime=now", check=False).returncode == 0,
             "the requeued job to accept a new start time", timeout=30)
    out, err = study.communicate(timeout=600)
    assert study.returncode == 0, err
    t_slurm = time.monotonic() - t0

    run_json = json.loads((Path(victim["run_dir"]) / "run.json").read_text())
    assert run_json["status"] == "completed"
    assert run_json.get("resumed_from_step", 0) > 0, "the requeued job resumed from its checkpoint"
    log = Path(by_key_of(record(tmp_path))[f"{victim['label']}/core"]["slurm"]["log"]).read_text()
    assert "restart 1" in log and "resuming from" in log, log

    local = run(study_argv(tmp_path, fineflow, "escape,tapoff", 1, executor="local"), env, timeout=900)
    assert local.returncode == 0, local.stderr
    t_local = time.monotonic() - t0 - t_slurm
    slurm_db, local_db = database(tmp_path / "slurm.db"), database(tmp_path / "local.db")
    assert len(slurm_db["runs"]) == 4 and all(status == "completed" for _, _, status, _ in slurm_db["runs"])
    assert any(name == "critical_radius" for _, _, name, _, _ in slurm_db["metrics"]), slurm_db["metrics"]
    assert slurm_db == local_db, "the cluster's runs, the requeued one included, equal the local ones"
    print(f"\nreal smoke escape + tap-off: through Slurm {t_slurm:.1f} s (one job requeued), local {t_local:.1f} s")
