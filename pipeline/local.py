"""The local executor: a pool of `--workers` threads, each running one job at a time as a child
process (`fineflow run`, or YADE's run_case.py) in its own process group, behind the study loop
(pipeline/runner.py). A worker first reuses a job complete already (measured if need be and
ingested), else resumes a run cut off mid-run from its checkpoint (Runner.resume_or_replace) or
replaces the old run folder, runs the solver, then measures and ingests the run."""
from __future__ import annotations

import os
import signal
import threading
import time
from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait
from pathlib import Path

from fineflow_formats.run_folder import read_run

from .runner import Executor, Job, _format_seconds, _log_tail
from .solvers import CommandError, spawn, yade_resume_argv, yade_run_argv


class LocalPool(Executor):
    waiting = "left"
    tells_eta = True
    interrupt_text = "stopping the running cases; run the same command again to resume"

    def __init__(self):
        self.lock = threading.Lock()
        self.children: dict[str, object] = {}
        self.pool: ThreadPoolExecutor | None = None
        self.pending: dict = {}  # future -> job

    def open(self, jobs: list[Job]) -> None:
        self.pool = ThreadPoolExecutor(max_workers=self.runner.o.workers)

    def close(self) -> None:
        if self.pool is not None:
            self.pool.shutdown(wait=True)
            self.pool = None

    def slots(self) -> int:
        return max(0, self.runner.o.workers - len(self.pending))

    def active(self) -> int:
        return len(self.pending)

    def submit(self, jobs: list[Job]) -> None:
        for job in jobs:
            job.status = "running"
            self.pending[self.pool.submit(self.execute, job)] = job

    def poll(self) -> list[Job]:
        if not self.pending:
            return []
        done, _ = wait(self.pending, timeout=min(1.0, self.runner.o.progress_seconds), return_when=FIRST_COMPLETED)
        ended = []
        for f in done:
            ended.append(self.pending.pop(f))
            f.result()
        return ended

    def cancel(self) -> None:
        with self.lock:
            for child in list(self.children.values()):
                try:
                    os.killpg(child.pid, signal.SIGTERM)
                except ProcessLookupError:
                    pass

    def running_text(self, job: Job) -> str:
        return (f"{job.key}: {job.progress or 'starting'} "
                f"({_format_seconds(time.monotonic() - (job.started or time.monotonic()))})")

    # -- one job, on a worker ----------------------------------------------------------------
    def execute(self, job: Job) -> None:
        r = self.runner
        job.started = time.monotonic()
        try:
            if r.reuse(job):
                return
            resume = r.resume_or_replace(job)
            self._run_solver(job, resume)
            if resume and job.error and not r.stopping and self._untouched(job):
                # the solver refused the checkpoint (another YADE, a changed build): as a refused
                # resume leaves the folder as it was, the next invocation would refuse it again
                r._say(f"pipeline: {job.key}: starting again: the resume was refused ({job.error})")
                r._replace_old_folder(job)
                job.error = None
                self._run_solver(job, False)
            if r.stopping:
                return
            r.finish(job)
        except CommandError as e:
            job.status = "failed"
            job.error = str(e)
        except OSError as e:
            job.status = "failed"
            job.error = f"{type(e).__name__}: {e}"
        finally:
            job.wall_seconds = time.monotonic() - job.started

    @staticmethod
    def _untouched(job: Job) -> bool:
        run = read_run(job.run_dir, required=False) or {}
        return run.get("status") not in ("completed", "failed")

    def _run_solver(self, job: Job, resume: bool) -> None:
        r = self.runner
        if job.solver == "core":
            argv = (r.ff.resume_argv(job.run_dir, r.o.threads) if resume
                    else r.ff.run_argv(job.case_file, job.run_dir, r.o.threads))
            env = None
        else:
            argv = (yade_resume_argv(job.run_dir, r.o.yade) if resume
                    else yade_run_argv(job.case_file, job.run_dir, r.o.yade))
            # run_case.py asks `fineflow case` for the case id and initial world: the same binary
            # as the core runs, so both solvers' runs carry the same case id
            env = dict(os.environ, OMP_NUM_THREADS=str(r.o.threads), FINEFLOW_BINARY=r.ff.path)
        if not resume:
            job.log.unlink(missing_ok=True)  # a resumed run's console output goes on after the earlier one's
        with self.lock:
            # Runner.stop sets `stopping` before cancel takes the lock: a child started here is
            # either killed by cancel or never started
            if r.stopping:
                return
            try:
                child = spawn(argv, job.log, env)
            except OSError as e:
                raise CommandError(f"{argv[0]}: cannot start ({e})") from None
            self.children[job.key] = child
        rc = child.wait()
        with self.lock:
            self.children.pop(job.key, None)
        if rc != 0:
            job.error = f"{Path(argv[0]).name} exited {rc}: {_log_tail(job.log)}"
