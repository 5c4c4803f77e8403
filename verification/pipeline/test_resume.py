"""A run cut off mid-run (its pipeline killed outright) is resumed from its checkpoint by the
local executor when the checkpoint is of this code version and this case, and started again
otherwise (pipeline/runner.py, Runner.resume_or_replace, which the Slurm executor uses too;
docs/pipeline.md, "Resume").

The fake solver (fake_fineflow.py) writes a checkpoint after step 3 of its 10 and continues
from it on `run --resume`; `fineflow case` and `fineflow db ingest` are the real ones."""
import io
import json
import os
import signal
import subprocess
import time
from collections import Counter
from pathlib import Path

import pytest

from conftest import FAKE, FAKE_YADE, REPO, fake_env, fake_study, runs_logged, state
from pipeline.runner import Executor, Job, Options, Runner
from pipeline.solvers import YADE_RUN_CASE, Fineflow, yade_resume_argv
from pipeline.sweeps import CaseSpec

CHECKPOINT_STEP = 3


def study_args(tmp: Path, solver: str) -> list:
    return ["--solver", solver, "--yade", FAKE_YADE] if solver == "yade" else []


def kill_mid_run(fineflow: Path, tmp: Path, solver: str = "core") -> dict[str, Path]:
    """Starts a tapoff study (3 cases, all running at once) and kills the pipeline outright
    (SIGKILL: no handler runs) once every run has written its checkpoint; returns the run folders
    by label. Each solver died with the pipeline (PR_SET_PDEATHSIG), leaving run.json `running`
    and a file the test writes, earlier.txt, as the folder's earlier files."""
    args = ["/usr/bin/python3", "-m", "pipeline", "study", "paper", "--scale", "smoke", "--seeds", "1", "--only", "tapoff",
            "--fineflow", FAKE, "--db", tmp / "study.db", "--runs", tmp / "runs", "--no-report",
            "--code-version", "fake-v1", "--threads", "1", "--workers", "3", "--progress-seconds", "0.2",
            *study_args(tmp, solver)]
    env = dict(os.environ, PYTHONPATH=str(REPO),
               **fake_env(fineflow, tmp, FAKE_SLEEP="8", FAKE_CHECKPOINT_AT=str(CHECKPOINT_STEP)))
    child = subprocess.Popen([str(a) for a in args], cwd=REPO, env=env, stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    found = []
    while len(found) < 3 and time.monotonic() < deadline:
        found = [cp for cp in (tmp / "runs").glob(f"*/{solver}/checkpoint.json")
                 if not cp.parent.parent.is_symlink()]  # RUNS/<case_id>, not RUNS/<label>
        time.sleep(0.05)
    child.kill()
    child.wait(timeout=30)
    assert len(found) == 3, f"not every run wrote a checkpoint: {found}"
    time.sleep(0.5)  # the solvers die with the pipeline: let them go
    folders = {}
    for cp in found:
        run_dir = cp.parent
        run = json.loads((run_dir / "run.json").read_text())
        assert run["status"] == "running", run
        (run_dir / "earlier.txt").write_text("written before the interruption\n")
        folders[Path(run["case_file"]).stem] = run_dir
    return folders


def resume_lines(err: str) -> list[str]:
    return sorted(l for l in err.splitlines() if "resuming from step" in l or "starting again" in l)


def test_killed_runs_are_resumed_from_a_checkpoint_of_this_version_and_started_again_otherwise(fineflow, tmp_path):
    folders = kill_mid_run(fineflow, tmp_path)
    kept, other_version, refused = sorted(folders)
    cp_file = folders[other_version] / "checkpoint.json"
    cp = json.loads(cp_file.read_text())
    cp["record"]["code_version"] = "fake-v0"
    cp_file.write_text(json.dumps(cp))

    again = fake_study(fineflow, tmp_path, "tapoff", 1, FAKE_REFUSE_RESUME=refused)
    assert again.returncode == 0, again.stderr
    lines = resume_lines(again.stderr)
    step = f"resuming from step {CHECKPOINT_STEP} (checkpoint of fake-v1)"
    assert lines[:3] == [f"pipeline: {kept}/core: {step}",
                         f"pipeline: {other_version}/core: starting again: checkpoint of another code version fake-v0",
                         f"pipeline: {refused}/core: {step}"], again.stderr
    # the solver refused the checkpoint: started again at once, not left for every invocation to refuse
    assert lines[3].startswith(f"pipeline: {refused}/core: starting again: the resume was refused "
                               f"(fake_fineflow.py exited 2"), lines
    assert len(lines) == 4, lines
    calls = Counter(runs_logged(tmp_path))
    assert calls == Counter({f"run {kept}": 1, f"resume {kept} {CHECKPOINT_STEP}": 1,
                             f"run {other_version}": 2,
                             f"run {refused}": 2, f"resume {refused} {CHECKPOINT_STEP}": 1}), calls
    run = json.loads((folders[kept] / "run.json").read_text())
    assert run["status"] == "completed" and run["resumed_from_step"] == CHECKPOINT_STEP
    assert (folders[kept] / "earlier.txt").exists(), "the kept folder's earlier files stay"
    assert not (folders[kept] / "checkpoint.json").exists()
    for label in (other_version, refused):
        assert not (folders[label] / "earlier.txt").exists(), f"{label}: the folder was replaced"
        assert "resumed_from_step" not in json.loads((folders[label] / "run.json").read_text())
    assert {j["label"]: j["status"] for j in state(tmp_path)["jobs"]} == dict.fromkeys(folders, "done")


def test_a_killed_yade_run_is_resumed_by_run_case_resume(fineflow, tmp_path):
    folders = kill_mid_run(fineflow, tmp_path, "yade")
    again = fake_study(fineflow, tmp_path, "tapoff", 1, extra_args=study_args(tmp_path, "yade"))
    assert again.returncode == 0, again.stderr
    assert resume_lines(again.stderr) == sorted(
        f"pipeline: {label}/yade: resuming from step {CHECKPOINT_STEP} (checkpoint of fake-v1)" for label in folders)
    assert Counter(runs_logged(tmp_path)) == Counter(
        [f"run {label}" for label in folders] + [f"resume {label} {CHECKPOINT_STEP}" for label in folders])
    for run_dir in folders.values():
        assert (run_dir / "earlier.txt").exists()
        assert json.loads((run_dir / "run.json").read_text())["status"] == "completed"


# -- the decision alone, on folders written by hand ---------------------------------------------
def job_in(tmp: Path, status: str | None, checkpoint: dict | None) -> Job:
    spec = CaseSpec(label="a", sweep="escape", parameter="z0", value=0.7, seed=1, document={})
    job = Job(spec=spec, solver="core", case_file=tmp / "a.json", case_id="00000000000000aa",
              run_dir=tmp / "00000000000000aa" / "core", log=tmp / "00000000000000aa" / "core.log")
    job.run_dir.mkdir(parents=True)
    if status:
        (job.run_dir / "run.json").write_text(json.dumps({"status": status, "code_version": "v1"}))
    if checkpoint is not None:
        (job.run_dir / "checkpoint.json").write_text(json.dumps(checkpoint))
    return job


def core_checkpoint(case_id="00000000000000aa", version="v1-0-gabcdef123456", step=700):
    return {"format": "fineflow-checkpoint", "version": 1, "case_id": case_id, "code_commit": "abc",
            "record": {"code_version": version}, "engine": {"steps": step}}


def yade_checkpoint(case_id="00000000000000aa", version="v1-0-gabcdef1", step=40000):
    return {"format": "fineflow-yade-checkpoint", "version": 1, "case_id": case_id, "code_version": version,
            "step": step}


@pytest.mark.parametrize("status, checkpoint, interrupted, said", [
    ("running", core_checkpoint(), None, "resuming from step 700 (checkpoint of v1-0-gabcdef123456)"),
    (None, core_checkpoint(), None, "resuming from step 700 (checkpoint of v1-0-gabcdef123456)"),
    # YADE's version has git's default abbreviation: the same code as the core's 12 digits
    ("running", yade_checkpoint(), None, "resuming from step 40000 (checkpoint of v1-0-gabcdef1)"),
    ("running", core_checkpoint(version="v1-1-g0123456789ab"), None,
     "starting again: checkpoint of another code version v1-1-g0123456789ab"),
    ("running", yade_checkpoint(case_id="00000000000000bb"), None, "starting again: checkpoint of another case 00000000000000bb"),
    ("running", None, None, "starting again: the interrupted run left no checkpoint"),
    ("running", {"format": "something"}, None, "starting again: unreadable checkpoint ("),
    ("running", dict(core_checkpoint(), engine={}), None, "starting again: unreadable checkpoint ("),
    ("failed", core_checkpoint(), None, "starting again: the earlier run failed"),
    # Slurm: a task that failed by itself (FAILED) is not resumed, whatever run.json says
    ("running", core_checkpoint(), False, "starting again: the earlier attempt was not cut off from outside"),
    ("failed", core_checkpoint(), True, "resuming from step 700"),
])
def test_resume_or_replace(tmp_path, status, checkpoint, interrupted, said):
    job = job_in(tmp_path, status, checkpoint)
    stream = io.StringIO()
    options = Options(runs=tmp_path, db=tmp_path / "none.db", study="s", code_version="v1-0-gabcdef123456",
                      progress_seconds=0.0, stream=stream)
    runner = Runner(Fineflow("/bin/false"), options, Executor())
    kept = runner.resume_or_replace(job, interrupted)
    assert stream.getvalue().startswith(f"pipeline: a/core: {said}"), stream.getvalue()
    assert kept == said.startswith("resuming")
    assert job.run_dir.exists() == kept, "kept, or replaced"


def test_the_resume_argv(tmp_path):
    """As pipeline/slurm_job.sh runs a resume: `fineflow run --resume DIR`, `yade -n -x
    run_case.py --resume DIR`."""
    assert Fineflow("/x/fineflow").resume_argv(tmp_path, 3) == ["/x/fineflow", "run", "--resume", str(tmp_path),
                                                                "--threads", "3"]
    assert yade_resume_argv(tmp_path, "yade1") == ["yade1", "-n", "-x", str(YADE_RUN_CASE), "--resume", str(tmp_path)]
    script = (REPO / "pipeline" / "slurm_job.sh").read_text()
    assert '"$fineflow" run --resume "$run_dir"' in script
    assert '"$yade" -n -x "$run_case" --resume "$run_dir"' in script
