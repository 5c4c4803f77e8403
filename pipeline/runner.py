"""The study loop: a study's jobs driven through an executor, resumable.

A job is one case run by one solver. Its run folder is RUNS/<case_id>/<solver>/ (docs/formats.md)
and the child's console output goes beside it, RUNS/<case_id>/<solver>.log; RUNS/<label> links to
RUNS/<case_id>. The study's own record (every job planned into the runs folder, what happened to
it) is RUNS/studies/<study>.json.

`Runner.run` is the one loop (done runs reused, failed ones retried or skipped, progress lines,
ingest, the study record, interruption); an `Executor` runs the jobs it is handed: the local pool
of workers (pipeline/local.py) or Slurm job arrays (pipeline/slurm.py)."""
from __future__ import annotations

import json
import os
import re
import shutil
import signal
import socket
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

from fineflow_formats.run_folder import (RunFolderError, read_checkpoint_summary, read_json, read_metrics, read_run,
                                        write_json)

from . import cost
from . import db as results
from .solvers import CommandError, Fineflow, same_code_version
from .sweeps import CaseSpec


def runner_alive(job: dict) -> bool | None:
    """Whether the pipeline that marked a job running is still alive: None when it ran on another
    host (this one cannot tell)."""
    if job.get("host") != socket.gethostname() or not isinstance(job.get("pid"), int):
        return None if job.get("host") else False
    try:
        os.kill(job["pid"], 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def link_labels(jobs: list, runs: Path, out=sys.stderr) -> None:
    """Beside each case's run folder RUNS/<case_id>, a link named by the case's label
    (RUNS/spreading-psi1p5-quick-s2 -> <case_id>), so a run is found by name. A link that points
    elsewhere (the case's id changed with the code) is replaced; anything else of that name is
    left alone, and said."""
    for job in jobs:
        if not job.case_id:
            continue
        link = runs / job.spec.label
        if link.is_symlink():
            if os.readlink(link) == job.case_id:
                continue
            link.unlink()
        elif link.exists():
            print(f"pipeline: warning: {link} exists and is not a link: no link to {job.case_id} by its label", file=out)
            continue
        runs.mkdir(parents=True, exist_ok=True)
        os.symlink(job.case_id, link)


def read_option_json(path: Path, option: str, error: type[Exception]):
    """A JSON file named by a command-line option (--tolerances, --reference); unreadable or not
    JSON is `error` naming the option and the file."""
    try:
        return json.loads(Path(path).read_text())
    except OSError as e:
        raise error(f"{option}: cannot read {path}: {e}") from None
    except ValueError as e:
        raise error(f"{option}: {path} is not JSON: {e}") from None


@dataclass
class Job:
    spec: CaseSpec
    solver: str
    case_file: Path
    case_id: str
    run_dir: Path
    log: Path
    status: str = "pending"  # pending | running | done | reused | failed
    error: str | None = None
    wall_seconds: float | None = None
    started: float | None = None
    progress: str = ""
    particles: int | None = None       # from `fineflow case`: what the run costs (pipeline/cost.py)
    planned_steps: int | None = None
    particle_steps: float | None = None  # every phase at its step budget: the most the run costs
    phase_steps: dict | None = None      # each phase's step budget (what the estimate counts a share of)
    profile: str | None = None         # the case's model profile (YADE's throughput depends on it)
    slurm: dict | None = None          # the Slurm executor's record of the job (pipeline/slurm.py)

    @property
    def key(self) -> str:
        return f"{self.spec.label}/{self.solver}"


@dataclass
class Options:
    runs: Path
    db: Path
    study: str
    workers: int = 1
    threads: int = 1
    code_version: str = "unknown"
    retry_failed: bool = True
    progress_seconds: float = 10.0
    yade: str = "yade"
    case_keys: dict = field(default_factory=dict)  # --set: the keys set in every case (pipeline/overrides.py)
    stream: object = field(default=sys.stderr)


PROGRESS_LINE = re.compile(r"^\[(?P<phase>[^\]]+)\] step (?P<step>\d+)/(?P<total>\d+) \((?P<pct>[0-9.]+)%\)")


def last_progress(log: Path) -> str:
    """The child's latest progress line (core/io/provenance.cpp Progress), shortened."""
    try:
        with open(log, "rb") as f:
            f.seek(0, os.SEEK_END)
            f.seek(max(0, f.tell() - 4096))
            lines = f.read().decode(errors="replace").splitlines()
    except OSError:
        return ""
    for line in reversed(lines):
        m = PROGRESS_LINE.match(line.strip())
        if m:
            return f"{m['phase']} {float(m['pct']):.0f}%"
    return ""


def _log_tail(log: Path, n: int = 3) -> str:
    try:
        lines = [l for l in log.read_text(errors="replace").splitlines() if l.strip()]
    except OSError:
        return ""
    return " | ".join(lines[-n:])


def _format_seconds(s: float | None) -> str:
    if s is None:
        return "?"
    s = int(round(s))
    if s >= 3600:
        return f"{s // 3600}h{(s % 3600) // 60:02d}m"
    if s >= 60:
        return f"{s // 60}m{s % 60:02d}s"
    return f"{s}s"


class Executor:
    """What runs a study's jobs behind the one loop (Runner.run). The loop hands it jobs with
    `submit`, asks with `poll` which have ended, and on an interruption calls `cancel`; the rest
    has defaults that suit an executor which runs everything it is handed:

    - open(jobs) / close(): before the first and after the last job (close waits for what runs);
    - adopt(job): whether the executor settles the job before the loop plans it (Slurm: a run
      complete already, reused here; a job submitted earlier is re-attached by `submit`);
    - slots(): how many more jobs it takes now (None: any number), active(): how many it holds;
    - submit(jobs): runs or queues them (their status: running or pending);
    - poll(): waits a little and returns the jobs that ended since (done, reused or failed; one
      still `running` was cut off by `cancel` and is run again next time);
    - cancel(): the study was interrupted (the local pool stops its children; Slurm's tasks go
      on, and the next invocation re-attaches them);
    - what the record and the progress line say of it: record_fields(), `waiting` (the word for
      jobs not yet running), `tells_eta`, running_text(job), interrupt_text, skipped_error()."""

    waiting = "left"
    tells_eta = False
    interrupt_text = "stopping; run the same command again to resume"

    def bind(self, runner: "Runner") -> None:
        self.runner = runner

    def open(self, jobs: list[Job]) -> None:
        pass

    def close(self) -> None:
        pass

    def adopt(self, job: Job) -> bool:
        return False

    def slots(self) -> int | None:
        return None

    def active(self) -> int:
        raise NotImplementedError

    def submit(self, jobs: list[Job]) -> None:
        raise NotImplementedError

    def poll(self) -> list[Job]:
        raise NotImplementedError

    def cancel(self) -> None:
        pass

    def record_fields(self) -> dict:
        return {}

    def running_text(self, job: Job) -> str:
        return f"{job.key}: {job.progress or 'starting'}"

    def skipped_error(self, earlier: str | None) -> str:
        return "failed in an earlier invocation (not retried: --skip-failed)"


class Runner:
    """A study: its jobs, what is done already, the study record, and the loop that drives an
    executor (pipeline/local.py's LocalPool, pipeline/slurm.py's SlurmExecutor)."""

    def __init__(self, fineflow: Fineflow, options: Options, executor: Executor):
        self.ff = fineflow
        self.o = options
        self.stopping = False
        self.say_lock = threading.RLock()  # reentrant: the signal handler says things on the main thread
        self.stale_binary_warned = False
        self._completed_in_db: dict[str, set[str]] = {}
        self.state_file = options.runs / "studies" / f"{options.study}.json"
        self.executor = executor
        executor.bind(self)

    # -- what is already done -----------------------------------------------------------------
    def completed_here(self, job: Job) -> bool:
        run = read_run(job.run_dir, required=False)
        return bool(run and run.get("status") == "completed" and same_code_version(self.o.code_version, run.get("code_version")))

    def completed_in_db(self, job: Job) -> bool:
        if job.solver not in self._completed_in_db:  # read once: only runs ingested before this study count
            self._completed_in_db[job.solver] = results.completed_cases(self.o.db, job.solver, self.o.code_version)
        return job.case_id in self._completed_in_db[job.solver]

    def needs_metrics(self, job: Job) -> bool:
        m = read_metrics(job.run_dir, required=False)
        return not m or m.get("code_version") != self.o.code_version

    # -- one job -------------------------------------------------------------------------------
    def reuse(self, job: Job) -> bool:
        """Whether the job is complete already (its run folder, or the database): then it is
        measured if need be, ingested, and marked reused."""
        if self.completed_here(job):
            if self.needs_metrics(job):
                self.ff.metrics(job.run_dir)
            self.ff.ingest(job.run_dir, self.o.db, self.o.study)
            job.status = "reused"
            return True
        if not job.run_dir.exists() and self.completed_in_db(job):
            job.status = "reused"  # ran elsewhere and was ingested from there
            return True
        return False

    def finish(self, job: Job, ingest_unfinished: bool = True) -> None:
        """After the solver ended (here or on a cluster): a completed run is measured (unless its
        metrics are there already) and ingested; anything else is a failure, ingested too (its
        error goes into the database) unless it was cut off mid-run and `ingest_unfinished` is
        false. `job.error` may already say how the solver ended."""
        run = read_run(job.run_dir, required=False) or {}
        self._note_binary_version(run)
        if run.get("status") != "completed":
            job.status = "failed"
            job.error = run.get("error") or job.error or f"run.json status {run.get('status')!r}"
            if run and (run.get("status") == "failed" or ingest_unfinished):
                self._ingest_quietly(job)
            return
        try:
            if self.needs_metrics(job):
                self.ff.metrics(job.run_dir)
        except CommandError as e:
            # the run itself is good: keep it (its cost) in the database; a later invocation
            # computes the metrics without running the case again
            job.status, job.error = "failed", f"metrics: {e}"
            self._ingest_quietly(job)
            return
        self.ff.ingest(job.run_dir, self.o.db, self.o.study)
        job.status, job.error = "done", None

    def resume_or_replace(self, job: Job, interrupted: bool | None = None) -> bool:
        """The one decision of both executors on the run folder an earlier attempt left: True when
        it is kept, to be resumed from its checkpoint (the run was cut off from outside and its
        checkpoint.json is of this code version and this case); otherwise the folder is replaced
        (`_replace_old_folder`) and False. `interrupted`: whether the earlier attempt was cut off
        from outside (Slurm knows it from the task's state); None: judged by run.json, whose status
        a killed solver leaves `running` (neither completed nor failed). The progress line says
        which and why."""
        if not job.run_dir.exists():
            return False
        run = read_run(job.run_dir, required=False) or {}
        status = run.get("status")
        if interrupted is None:
            interrupted = status not in ("completed", "failed")
        why = None
        if not interrupted:
            if status == "failed":
                why = "the earlier run failed"
            elif status == "completed":
                why = f"the completed run is of another code version {run.get('code_version')}"
            else:
                why = f"the earlier attempt was not cut off from outside (run.json status {status!r})"
        else:
            try:
                cp = read_checkpoint_summary(job.run_dir)
            except RunFolderError as e:
                cp, why = None, f"unreadable checkpoint ({e})"
            if cp is None:
                why = why or "the interrupted run left no checkpoint"
            elif cp["case_id"] != job.case_id:
                why = f"checkpoint of another case {cp['case_id']}"
            elif not same_code_version(self.o.code_version, cp["code_version"]):
                why = f"checkpoint of another code version {cp['code_version']}"
            else:
                self._say(f"pipeline: {job.key}: resuming from step {cp['step']} (checkpoint of {cp['code_version']})")
                return True
        self._say(f"pipeline: {job.key}: starting again: {why}")
        self._replace_old_folder(job)
        return False

    def _replace_old_folder(self, job: Job) -> None:
        """A folder from another code version, or an interrupted or failed run, is replaced.
        A completed or failed one is ingested first, so the database keeps it (drift needs it)."""
        if not job.run_dir.exists():
            return
        run = read_run(job.run_dir, required=False)
        if run and run.get("status") in ("completed", "failed"):
            self._ingest_quietly(job)
        shutil.rmtree(job.run_dir)

    def _ingest_quietly(self, job: Job) -> None:
        try:
            self.ff.ingest(job.run_dir, self.o.db, self.o.study)
        except CommandError as e:
            job.error = (job.error + "; " if job.error else "") + f"ingest: {e}"

    def _note_binary_version(self, run: dict) -> None:
        version = run.get("code_version")
        if version and not same_code_version(self.o.code_version, version) and not self.stale_binary_warned:
            self.stale_binary_warned = True
            self._say(f"pipeline: warning: the solver wrote code_version {version!r} but the current code version "
                      f"is {self.o.code_version!r}: rebuild (cmake --build build/release), or resume will run "
                      f"these cases again")

    # -- the study -----------------------------------------------------------------------------
    def job_record(self, j: Job) -> dict:
        """One job as the study record keeps it (pipeline status reads it)."""
        record = {"label": j.spec.label, "sweep": j.spec.sweep, "solver": j.solver, "case_id": j.case_id,
                  "case_file": str(j.case_file), "run_dir": str(j.run_dir), "log": str(j.log), "status": j.status,
                  "error": j.error, "wall_seconds": j.wall_seconds, "particles": j.particles,
                  "planned_steps": j.planned_steps, "particle_steps": j.particle_steps, "phase_steps": j.phase_steps,
                  "profile": j.profile,
                  "code_version": self.o.code_version, "threads": self.o.threads}
        if j.status == "running":
            # who runs it, so that `pipeline status` can tell a run whose pipeline was killed
            record.update(host=socket.gethostname(), pid=os.getpid())
            if j.started is not None:
                record["started"] = time.strftime("%Y-%m-%dT%H:%M:%SZ",
                                                  time.gmtime(time.time() - (time.monotonic() - j.started)))
        if j.slurm:
            record["slurm"] = j.slurm
        return record

    def save_state(self, jobs: list[Job]) -> None:
        """Rewrite the study record: this invocation's jobs, and every job of earlier (or other)
        invocations into the same runs folder that this one does not plan (another --only), kept
        as they were; one whose pipeline is gone is no longer running but left."""
        mine = {(j.spec.label, j.solver): self.job_record(j) for j in jobs}
        old = read_json(self.state_file, required=False) or {}
        merged = []
        for before in old.get("jobs", []):
            key = (before.get("label"), before.get("solver"))
            if key in mine:
                merged.append(mine.pop(key))
                continue
            before = dict(before)
            before.setdefault("code_version", old.get("code_version"))
            if before.get("status") == "running" and not before.get("slurm") and runner_alive(before) is False:
                before["status"] = "pending"
                for k in ("pid", "host", "started"):
                    before.pop(k, None)
            merged.append(before)
        merged += mine.values()
        write_json(self.state_file, {
            "study": self.o.study, "code_version": self.o.code_version, "db": str(self.o.db),
            "updated": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), "case_keys": self.o.case_keys, "jobs": merged,
            **self.executor.record_fields()})

    def previous_failures(self) -> dict[str, str | None]:
        """The jobs of this code version that failed in an earlier invocation, with their errors."""
        old = read_json(self.state_file, required=False) or {}
        return {f"{j['label']}/{j['solver']}": j.get("error") for j in old.get("jobs", [])
                if j.get("status") == "failed" and j.get("code_version", old.get("code_version")) == self.o.code_version}

    def stop(self, *_):
        self.stopping = True
        self.executor.cancel()

    def run(self, jobs: list[Job]) -> list[Job]:
        """The study loop: every job not done already, through the executor, until all ended or
        the study is interrupted (Ctrl-C, SIGTERM); the study record is rewritten whenever a job
        ends."""
        self.executor.open(jobs)
        skip = {} if self.o.retry_failed else self.previous_failures()
        todo = []
        for j in jobs:
            if j.status == "failed":
                continue  # refused before running (an invalid case file)
            if self.executor.adopt(j):
                continue
            if j.key in skip:
                j.status, j.error = "failed", self.executor.skipped_error(skip[j.key])
            else:
                todo.append(j)
        self.save_state(jobs)
        old_handlers = {s: signal.signal(s, self._on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
        started = time.monotonic()
        last_print = 0.0
        try:
            try:
                queue = list(todo)
                while queue or self.executor.active():
                    if queue and not self.stopping:
                        n = self.executor.slots()
                        batch, queue = (queue, []) if n is None else (queue[:n], queue[n:])
                        if batch:
                            self.executor.submit(batch)
                    if not self.executor.active() and (self.stopping or not queue):
                        break
                    now = time.monotonic()
                    if now - last_print >= self.o.progress_seconds:
                        last_print = now
                        self.print_progress(jobs, now - started)
                    ended = self.executor.poll()
                    for job in ended:
                        if self.stopping and job.status == "running":
                            job.status, job.error = "pending", None  # interrupted: run again next time
                        self._report_finished(job)
                    if ended:
                        self.save_state(jobs)
                    if self.stopping:
                        queue.clear()
            finally:
                self.executor.close()
        finally:
            for s, h in old_handlers.items():
                signal.signal(s, h)
            self.save_state(jobs)
        return jobs

    def _on_signal(self, signum, _frame):
        self.stop()  # first: telling the user may fail (a closed stderr) and must not prevent it
        self._say(f"pipeline: {signal.Signals(signum).name}: {self.executor.interrupt_text}")

    def _report_finished(self, job: Job) -> None:
        if job.status == "pending":
            return
        text = f"pipeline: {job.key} {job.status} ({_format_seconds(job.wall_seconds)})"
        if job.error:
            text += f": {job.error}"
        self._say(text)

    def _say(self, text: str) -> None:
        # progress is a courtesy: a closed or broken stderr must not stop the study. One write
        # under a lock: the local pool's workers say things too, and print's separate write of
        # the newline would let their lines run into the loop's
        try:
            with self.say_lock:
                self.o.stream.write(text + "\n")
                self.o.stream.flush()
        except (OSError, ValueError):
            pass

    def estimate(self, job: Job) -> float | None:
        """The job's estimated wall time (pipeline/cost.py), None without one."""
        e = cost.estimate_seconds(job.phase_steps, job.particles, job.profile, job.solver, self.o.threads)
        return e[0] if e else None

    def eta(self, jobs: list[Job]) -> float | None:
        """The whole study's remaining wall time: each left or running job's estimate, scaled by
        how long the jobs that ran in this invocation took against their estimates, less what a
        running job has run already; spread over the workers, never less than the longest job.
        A job without an estimate costs the mean of those that ran (None while none did)."""
        ran = [j for j in jobs if j.status == "done" and j.wall_seconds]
        measured = [(j.wall_seconds, self.estimate(j)) for j in ran]
        estimated = [(w, e) for w, e in measured if e]
        ratio = sum(w for w, _ in estimated) / sum(e for _, e in estimated) if estimated else 1.0
        mean = sum(w for w, _ in measured) / len(measured) if measured else None
        now = time.monotonic()
        left = []
        for j in jobs:
            if j.status not in ("pending", "running"):
                continue
            e = self.estimate(j)
            e = e * ratio if e is not None else mean
            if e is None:
                return None
            if j.status == "running" and j.started is not None:
                e = max(0.0, e - (now - j.started))
            left.append(e)
        return max(sum(left) / self.o.workers, max(left, default=0.0))

    def print_progress(self, jobs: list[Job], elapsed: float) -> None:
        counts = {s: sum(1 for j in jobs if j.status == s) for s in ("done", "reused", "failed", "running", "pending")}
        finished = counts["done"] + counts["reused"] + counts["failed"]
        line = (f"pipeline: {finished}/{len(jobs)} done ({counts['reused']} reused, {counts['failed']} failed), "
                f"{counts['running']} running, {counts['pending']} {self.executor.waiting}; elapsed {_format_seconds(elapsed)}")
        if self.executor.tells_eta:
            eta = self.eta(jobs)
            line += (f", ETA of the whole study {_format_seconds(eta)}"
                     + (time.strftime(" (about %H:%M UTC)", time.gmtime(time.time() + eta)) if eta is not None else ""))
        for j in jobs:
            if j.status == "running":
                j.progress = last_progress(j.log)
                line += "\n  " + self.executor.running_text(j)
        self._say(line)
