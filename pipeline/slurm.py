"""The Slurm executor (`study --executor slurm`, docs/cluster.md), behind the study loop
(pipeline/runner.py).

Each case and solver is one task of a job array; a task runs pipeline/slurm_job.sh, which runs
the case into its run folder on the shared filesystem (resuming from the folder's checkpoint
when an earlier attempt was preempted, requeued or ran out of time) and its `fineflow metrics`.
Only this side, the submitting process, writes the database: it ingests each run folder once
its task has ended. The study record (RUNS/studies/<study>.json) keeps every job's Slurm id, so
the same command run again re-attaches to tasks still queued or running, ingests those that
ended meanwhile, and submits only what is missing."""
from __future__ import annotations

import getpass
import os
import re
import shlex
import socket
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path

from fineflow_formats.run_folder import read_json

from . import cost
from .runner import Executor, Job
from .solvers import REPO_ROOT, YADE_RUN_CASE, CommandError

JOB_SCRIPT = REPO_ROOT / "pipeline" / "slurm_job.sh"
# Slurm's default MaxArraySize is 1001 (task ids 0..1000): larger groups are split
MAX_ARRAY_TASKS = 1000

# Slurm job states (squeue/sacct/scontrol spell them the same way)
ACTIVE_STATES = {"PENDING", "CONFIGURING", "RUNNING", "COMPLETING", "SUSPENDED", "REQUEUED", "REQUEUE_FED",
                 "REQUEUE_HOLD", "RESIZING", "SIGNALING", "STAGE_OUT", "STOPPED", "RESV_DEL_HOLD", "SPECIAL_EXIT"}
# ended because something outside the run stopped it: the next attempt continues from the run
# folder's checkpoint; a run that failed by itself (FAILED) starts over instead
STOPPED_FROM_OUTSIDE = {"TIMEOUT", "PREEMPTED", "CANCELLED", "NODE_FAIL", "BOOT_FAIL", "DEADLINE", "OUT_OF_MEMORY"}


class SlurmError(CommandError):
    """A Slurm command failed (sbatch refused a job, the controller did not answer, ...)."""


@dataclass
class SlurmOptions:
    partition: str | None = None
    account: str | None = None
    time: str | None = None               # sbatch --time for every job; None: from each case's estimate
    cpus_per_task: int = 1
    sbatch_args: list[str] = field(default_factory=list)
    throughput: float | None = None       # particle-steps/s per core; None: pipeline/cost.py's
    poll_seconds: float = 30.0
    checkpoint_interval: float = 600.0


@dataclass
class TaskState:
    state: str
    exit_code: str | None = None
    reason: str | None = None


def _run(argv: list[str], timeout: float = 120) -> subprocess.CompletedProcess:
    try:
        return subprocess.run(argv, capture_output=True, text=True, timeout=timeout)
    except FileNotFoundError:
        raise SlurmError(f"{argv[0]}: not found (is this a Slurm login node? Debian: slurm-client)") from None
    except subprocess.TimeoutExpired:
        raise SlurmError(f"{' '.join(argv)}: no answer within {timeout} s") from None


def _fail(argv: list[str], done: subprocess.CompletedProcess) -> SlurmError:
    text = " / ".join(l.strip() for l in (done.stderr or done.stdout).splitlines() if l.strip())
    return SlurmError(f"{' '.join(argv)} exited {done.returncode}: {text or '(no output)'}")


def expand_task_ids(text: str) -> list[int]:
    """The task ids of squeue's array notation: "3", "[0-3,7]", "[0-9%2]" (a throttle)."""
    text = text.strip("[]").split("%")[0]
    out: list[int] = []
    for part in filter(None, text.split(",")):
        lo, _, hi = part.partition("-")
        out += range(int(lo), int(hi or lo) + 1)
    return out


_SCONTROL_KEY = re.compile(r"(?:^|\s)([A-Za-z][A-Za-z0-9_/:]*)=")


def parse_scontrol(line: str) -> dict[str, str]:
    """One line of `scontrol show job -o`: its Key=value fields."""
    keys = list(_SCONTROL_KEY.finditer(line))
    return {m.group(1): line[m.end():(keys[i + 1].start() if i + 1 < len(keys) else len(line))].strip()
            for i, m in enumerate(keys)}


class Slurm:
    """The Slurm commands the executor uses: sbatch to submit, squeue to follow, and sacct (when
    the cluster keeps accounting) or scontrol for how a task ended."""

    def submit(self, argv: list[str]) -> str:
        done = _run(argv)
        if done.returncode != 0:
            raise _fail(argv, done)
        job_id = done.stdout.strip().split(";")[0]  # --parsable: "ID" or "ID;cluster"
        if not job_id.isdigit():
            raise SlurmError(f"{' '.join(argv)}: unexpected answer {done.stdout.strip()!r}")
        return job_id

    def queue(self, name: str) -> list[tuple[str, list[int], str, str, str]]:
        """Every task of this user's jobs named `name` the controller still holds, ended ones
        included: (array job id, task ids, state, reason, comment)."""
        argv = ["squeue", "--noheader", "--states=all", "--user", getpass.getuser(), "--name", name,
                "--format=%F|%K|%T|%r|%k", "--array"]
        done = _run(argv)
        if done.returncode != 0:
            raise _fail(argv, done)
        out = []
        for line in done.stdout.splitlines():
            parts = line.strip().split("|", 4)
            if len(parts) == 5 and parts[0].isdigit() and parts[1] not in ("", "N/A"):
                out.append((parts[0], expand_task_ids(parts[1]), parts[2], parts[3], parts[4]))
        return out

    def ended(self, job_id: str) -> TaskState | None:
        """How a task ended (state and exit code "code:signal"), or None when Slurm no longer
        knows it (no accounting, and the controller has purged it after MinJobAge)."""
        done = _run(["sacct", "--noheader", "--parsable2", "--allocations", "--jobs", job_id,
                     "--format=JobID,State,ExitCode,Reason"])
        if done.returncode == 0:
            for line in done.stdout.splitlines():
                jid, state, exit_code, reason = (line.split("|") + ["", "", ""])[:4]
                if jid == job_id and state:
                    return TaskState(state.split()[0], exit_code or None, reason or None)  # "CANCELLED by 0"
        done = _run(["scontrol", "show", "job", "--oneliner", job_id])
        if done.returncode == 0:
            for line in done.stdout.splitlines():
                fields = parse_scontrol(line)
                if f"{fields.get('ArrayJobId')}_{fields.get('ArrayTaskId')}" == job_id and "JobState" in fields:
                    return TaskState(fields["JobState"], fields.get("ExitCode"), fields.get("Reason"))
        return None


def manifest_line(job: Job) -> str:
    fields = [job.solver, str(job.case_file.resolve()), str(job.run_dir.resolve()), str(job.log.resolve())]
    for f in fields:
        if "\t" in f or "\n" in f:
            raise ValueError(f"{f!r}: a path with a tab or newline cannot go into a Slurm task list")
    return "\t".join(fields)


class SlurmExecutor(Executor):
    """Runs a study's jobs as Slurm job arrays (docs/cluster.md); same record, same database."""

    waiting = "queued in Slurm"

    def __init__(self, slurm_options: SlurmOptions, slurm: Slurm | None = None):
        self.so = slurm_options
        self.slurm = slurm or Slurm()
        self.submissions: list[dict] = []
        self.old_jobs: dict[str, dict] = {}
        self.tracked: list[Job] = []  # submitted (or re-attached) and not seen ending
        self.jobs: list[Job] = []

    def bind(self, runner) -> None:
        super().bind(runner)
        self.name = f"fineflow-{runner.o.study}"
        self.slurm_dir = runner.o.runs / "slurm" / runner.o.study

    # what the executor takes of the study (pipeline/runner.py, Runner)
    @property
    def o(self):
        return self.runner.o

    @property
    def ff(self):
        return self.runner.ff

    def save_state(self, jobs: list[Job]) -> None:
        self.runner.save_state(jobs)

    def _say(self, text: str) -> None:
        self.runner._say(text)

    @property
    def interrupt_text(self) -> str:
        return (f"stopping; the submitted jobs keep running (scancel --name {self.name} stops them); run the same "
                f"command again to re-attach")

    def record_fields(self) -> dict:
        return {"executor": "slurm", "slurm_job_name": self.name, "submissions": self.submissions,
                "submitter": {"host": socket.gethostname(), "pid": os.getpid()}}

    def running_text(self, job: Job) -> str:
        return f"{job.key} ({job.slurm['job_id']}): {job.progress or 'starting'}"

    def skipped_error(self, earlier: str | None) -> str:
        error = earlier or "failed in an earlier invocation"
        return error if "(not retried" in error else error + " (not retried: --skip-failed)"

    # -- sizing ----------------------------------------------------------------------------------
    def estimate_seconds(self, job: Job) -> float | None:
        if job.particle_steps is None:
            return None
        per_core = cost.throughput(job.solver, job.profile, self.so.throughput)
        return cost.wall_seconds(job.particle_steps, per_core, self.so.cpus_per_task)

    def time_limit(self, job: Job) -> str:
        if self.so.time:
            return self.so.time
        estimate = self.estimate_seconds(job)
        if estimate is None:
            raise ValueError(f"{job.key}: `fineflow case` gives no particle_steps for its time limit "
                             f"(rebuild fineflow, or give --time)")
        return cost.sbatch_time(cost.time_limit_minutes(estimate))

    # -- the executor ----------------------------------------------------------------------------
    def open(self, jobs: list[Job]) -> None:
        """The record of earlier invocations: their submissions (of this code version) and jobs;
        refused while another code version's jobs still run."""
        self.jobs = jobs
        old = read_json(self.runner.state_file, required=False) or {}
        same_version = old.get("code_version") == self.o.code_version
        self._refuse_while_other_version_runs(old)
        self.submissions = [s for s in old.get("submissions", []) if s.get("manifest")] if same_version else []
        self.old_jobs = {f"{j['label']}/{j['solver']}": j for j in old.get("jobs", [])
                         if j.get("code_version", old.get("code_version")) == self.o.code_version}
        self._adopt_unrecorded_submissions(self.old_jobs)

    def adopt(self, job: Job) -> bool:
        """A job keeps its Slurm record of an earlier invocation; one complete already is reused
        here, before anything is submitted."""
        before = self.old_jobs.get(job.key)
        if before and before.get("case_id") == job.case_id and before.get("slurm"):
            job.slurm = dict(before["slurm"])
        try:
            return self.runner.reuse(job)
        except CommandError as e:
            job.status, job.error = "failed", str(e)
            return True

    def slots(self) -> None:
        return None

    def active(self) -> int:
        # once interrupted, nothing is followed (a group submitted as the signal came included):
        # the tasks go on, and the next invocation re-attaches them
        return 0 if self.runner.stopping else len(self.tracked)

    def submit(self, jobs: list[Job]) -> None:
        """Jobs submitted earlier and not seen ending are re-attached: those that ended while no
        one watched are ingested now, and a failed one is a failure of an earlier invocation,
        submitted again unless --skip-failed. The others go out as job arrays."""
        attach = [j for j in jobs if j.slurm and j.slurm.get("job_id") and j.slurm.get("ended") is None]
        attached = {id(j) for j in attach}
        to_submit = [j for j in jobs if id(j) not in attached]
        for job in attach:
            job.status = "pending"
        for job in self._poll(attach, self.jobs):
            self.runner._report_finished(job)
        for job in attach:
            if job.status == "failed" and self.o.retry_failed:
                self._say(f"pipeline: {job.key}: submitting it again")
                to_submit.append(job)
            elif job.status == "failed":
                job.error += " (not retried: --skip-failed)"
        self.tracked += [j for j in attach if j.status in ("pending", "running")]
        for group in self._groups(to_submit):
            if self.runner.stopping:
                break
            self._submit(group, self.jobs)
            self.tracked += [j for j in group if j.status == "pending"]

    def poll(self) -> list[Job]:
        self._sleep(self.so.poll_seconds)
        ended = self._poll(self.tracked, self.jobs)
        self.tracked = [j for j in self.tracked if j.status in ("pending", "running")]
        return ended

    def cancel(self) -> None:
        # the tasks keep running on the cluster: the next invocation re-attaches to them
        self.tracked = []

    def _refuse_while_other_version_runs(self, old: dict) -> None:
        """Jobs of the record's other code version that are still queued or running would write
        the same run folders as this version's: the study waits until they are gone."""
        ids = {j["slurm"]["job_id"] for j in old.get("jobs", [])
               if (j.get("slurm") or {}).get("job_id") and j["slurm"].get("ended") is None
               and j.get("code_version", old.get("code_version")) != self.o.code_version}
        if not ids:
            return
        active = {f"{a}_{t}" for a, tasks, state, _, _ in self.slurm.queue(self.name) for t in tasks
                  if state in ACTIVE_STATES} & ids
        if active:
            raise SlurmError(f"{len(active)} job(s) of code version {old.get('code_version')} are still queued or "
                             f"running ({', '.join(sorted(active)[:5])}{', ...' if len(active) > 5 else ''}): they write "
                             f"the same run folders; wait for them, or stop them (scancel --name {self.name})")

    def _sleep(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while not self.runner.stopping and time.monotonic() < end:
            time.sleep(min(0.2, max(0.0, end - time.monotonic())))

    def _groups(self, jobs: list[Job]) -> list[list[Job]]:
        """Jobs that share a solver and a time limit share an array (at most MAX_ARRAY_TASKS)."""
        by_key: dict[tuple[str, str], list[Job]] = {}
        for job in jobs:
            by_key.setdefault((job.solver, self.time_limit(job)), []).append(job)
        out = []
        for group in by_key.values():
            out += [group[i:i + MAX_ARRAY_TASKS] for i in range(0, len(group), MAX_ARRAY_TASKS)]
        return out

    def _prepare_folder(self, job: Job) -> None:
        """A folder whose last attempt was stopped from outside (preempted, out of time,
        cancelled) and holds a checkpoint of this code version and case is kept: the task resumes
        it. Anything else is replaced, as the local executor does (Runner.resume_or_replace)."""
        self.runner.resume_or_replace(job, interrupted=(job.slurm or {}).get("state") in STOPPED_FROM_OUTSIDE)

    def _submit(self, group: list[Job], jobs: list[Job]) -> None:
        solver, limit = group[0].solver, self.time_limit(group[0])
        self.slurm_dir.mkdir(parents=True, exist_ok=True)
        serial = len(self.submissions) + 1
        manifest = (self.slurm_dir / f"{serial:03d}-{solver}.tasks").resolve()
        logs = (self.o.runs / "slurm" / "logs").resolve()
        logs.mkdir(parents=True, exist_ok=True)
        try:
            lines = "".join(manifest_line(j) + "\n" for j in group)
        except ValueError as e:
            for job in group:
                job.status, job.error = "failed", str(e)
            return
        for job in group:
            self._prepare_folder(job)
            job.log.parent.mkdir(parents=True, exist_ok=True)
        manifest.write_text(lines)
        argv = ["sbatch", "--parsable", f"--job-name={self.name}", f"--array=0-{len(group) - 1}",
                f"--cpus-per-task={self.so.cpus_per_task}", f"--time={limit}", f"--output={logs}/%A_%a.log",
                "--open-mode=append", "--requeue", f"--comment={manifest}"]
        if self.so.partition:
            argv.append(f"--partition={self.so.partition}")
        if self.so.account:
            argv.append(f"--account={self.so.account}")
        argv += self.so.sbatch_args
        yade_argv = shlex.split(self.o.yade) if self.o.yade else ["yade"]
        argv += [str(JOB_SCRIPT), str(manifest), str(Path(self.ff.path).resolve()), yade_argv[0], str(YADE_RUN_CASE),
                 f"{self.so.checkpoint_interval:g}"]
        # recorded before sbatch: if this process dies before it learns the id, the next one finds
        # the array by its comment (the manifest) instead of submitting it twice
        submission = {"manifest": str(manifest), "array_job_id": None, "solver": solver, "time": limit,
                      "tasks": [j.key for j in group], "submitted": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
        self.submissions.append(submission)
        for task, job in enumerate(group):
            job.slurm = {"manifest": str(manifest), "task": task, "job_id": None, "state": None, "time": limit}
            job.status = "pending"
        self.save_state(jobs)
        try:
            array_id = self.slurm.submit(argv)
        except SlurmError as e:
            self.submissions.remove(submission)
            for job in group:
                job.status, job.error, job.slurm = "failed", f"sbatch: {e}", None
            self.save_state(jobs)
            self._say(f"pipeline: {e}")
            return
        submission["array_job_id"] = array_id
        for job in group:
            self._attach(job.slurm, array_id, logs)
        self.save_state(jobs)
        self._say(f"pipeline: submitted {len(group)} {solver} run(s) as job array {array_id} "
                  f"(time limit {limit}, {self.so.cpus_per_task} cpu(s) each)")

    @staticmethod
    def _attach(slurm: dict, array_id: str, logs: Path) -> None:
        """A job's record once its array has an id: task TASK of it is job ARRAY_TASK."""
        task = slurm["task"]
        slurm.update(job_id=f"{array_id}_{task}", array_job_id=array_id, log=str(logs / f"{array_id}_{task}.log"),
                     state="PENDING", ended=None)

    def _adopt_unrecorded_submissions(self, old_jobs: dict[str, dict]) -> None:
        """Arrays submitted by a process that died before it recorded their id: found by their
        comment (the manifest), so their tasks are followed, not submitted again."""
        unknown = [s for s in self.submissions if not s.get("array_job_id")]
        if not unknown:
            return
        try:
            queue = self.slurm.queue(self.name)
        except SlurmError as e:
            self._say(f"pipeline: warning: cannot look for unrecorded submissions: {e}")
            return
        by_comment = {comment: array_id for array_id, _, _, _, comment in queue}
        logs = (self.o.runs / "slurm" / "logs").resolve()
        for s in unknown:
            array_id = by_comment.get(s["manifest"])
            if array_id is None:
                self.submissions.remove(s)  # never reached Slurm: its tasks are submitted again
                continue
            s["array_job_id"] = array_id
            for key in s["tasks"]:
                entry = old_jobs.get(key)
                if entry and (entry.get("slurm") or {}).get("manifest") == s["manifest"]:
                    self._attach(entry["slurm"], array_id, logs)
            self._say(f"pipeline: found job array {array_id} ({s['manifest']}), submitted before an interruption")

    def _poll(self, tracked: list[Job], jobs: list[Job]) -> list[Job]:
        """Each tracked job's state in the queue; the jobs that ended."""
        if not tracked:
            return []
        try:
            queue = self.slurm.queue(self.name)
        except SlurmError as e:
            self._say(f"pipeline: warning: {e} (retrying)")
            return []
        states = {}
        for array_id, tasks, state, reason, _ in queue:
            for task in tasks:
                states[f"{array_id}_{task}"] = (state, reason)
        changed = False
        ended = []
        for job in tracked:
            state, reason = states.get(job.slurm["job_id"], (None, None))
            if state in ACTIVE_STATES:
                status = "running" if state in ("RUNNING", "COMPLETING", "CONFIGURING") else "pending"
                if status == "running" and job.status != "running":
                    job.started = time.monotonic()
                changed |= job.status != status or job.slurm.get("state") != state
                job.status, job.slurm["state"], job.slurm["reason"] = status, state, reason
                continue
            self._ended(job)
            ended.append(job)
            changed = True
        if changed:
            self.save_state(jobs)
        return ended

    def _ended(self, job: Job) -> None:
        """The task is no longer queued or running: how it ended, then its run folder."""
        how = self.slurm.ended(job.slurm["job_id"])
        state = how.state if how else "UNKNOWN"
        job.slurm.update(state=state, exit_code=how.exit_code if how else None,
                         ended=time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()))
        if how and how.reason and how.reason != "None":
            job.slurm["reason"] = how.reason
        if job.started is not None:
            job.wall_seconds = time.monotonic() - job.started
        job.error = None
        try:
            self.runner.finish(job, ingest_unfinished=False)
        except CommandError as e:
            job.status, job.error = "failed", str(e)
        if job.status == "failed" and not (job.error or "").startswith("metrics:"):
            detail = (f"Slurm state {state}, exit code {job.slurm['exit_code']}" if how else
                      "no longer known to Slurm (no accounting, and purged after MinJobAge)")
            job.error = f"{detail}; log {job.slurm['log']}; {job.error}"


def check_available() -> str | None:
    """None when sbatch and squeue answer; otherwise why the executor cannot run."""
    for tool in ("sbatch", "squeue"):
        if not any(os.access(os.path.join(d, tool), os.X_OK) for d in os.environ.get("PATH", "").split(os.pathsep)):
            return f"{tool} is not on PATH (run the study from a Slurm login node)"
    return None
