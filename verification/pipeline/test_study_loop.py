"""The study loop (pipeline/runner.py, Runner.run) driven through a fake executor, without real
runs: a job that fails, jobs that end out of the order they were submitted in, the executor's
slots respected, an interruption that cancels the running jobs and leaves them to run again,
--skip-failed, jobs the executor settles itself (adopt), and the study record after each."""
import io
import json
import os
import signal
from pathlib import Path

import pytest

from pipeline.runner import Executor, Job, Options, Runner
from pipeline.solvers import Fineflow
from pipeline.sweeps import CaseSpec


def jobs_of(tmp: Path, labels) -> list[Job]:
    out = []
    for k, label in enumerate(labels):
        spec = CaseSpec(label=label, sweep="escape", parameter="z0", value=0.7, seed=1, document={})
        case_id = f"{k:016x}"
        out.append(Job(spec=spec, solver="core", case_file=tmp / "cases" / f"{label}.json", case_id=case_id,
                       run_dir=tmp / case_id / "core", log=tmp / case_id / "core.log"))
    return out


class FakeExecutor(Executor):
    """Runs nothing: `script` says, poll by poll, which submitted jobs end and how
    ({label: "done" | "failed"}); `interrupt_at` sends SIGINT to this process at that poll."""

    def __init__(self, script, slots=2, interrupt_at=None, settles=()):
        self.script = list(script)
        self.capacity = slots
        self.interrupt_at = interrupt_at
        self.settles = set(settles)
        self.running: list[Job] = []
        self.submitted: list[str] = []
        self.most_active = 0
        self.polls = 0
        self.cancelled = 0
        self.opened = self.closed = False

    def open(self, jobs):
        self.opened = True

    def close(self):
        self.closed = True

    def adopt(self, job):
        if job.spec.label in self.settles:
            job.status = "reused"
            return True
        return False

    def slots(self):
        return self.capacity - len(self.running)

    def active(self):
        return len(self.running)

    def submit(self, jobs):
        for job in jobs:
            job.status = "running"
            self.submitted.append(job.spec.label)
            self.running.append(job)
        self.most_active = max(self.most_active, len(self.running))

    def poll(self):
        self.polls += 1
        if self.interrupt_at == self.polls:
            os.kill(os.getpid(), signal.SIGINT)  # the loop's handler runs before kill returns
            ended, self.running = self.running, []  # their children stopped: they end still running
            return ended
        outcome = self.script.pop(0) if self.script else {}
        ended = [j for j in self.running if j.spec.label in outcome]
        for job in ended:
            job.status = outcome[job.spec.label]
            job.error = "fake failure" if job.status == "failed" else None
            job.wall_seconds = 1.0
            self.running.remove(job)
        return ended

    def cancel(self):
        self.cancelled += 1


def runner_of(tmp: Path, executor, retry_failed=True) -> tuple[Runner, io.StringIO]:
    stream = io.StringIO()
    options = Options(runs=tmp, db=tmp / "none.db", study="loop", workers=2, code_version="v1",
                      retry_failed=retry_failed, progress_seconds=0.0, stream=stream)
    return Runner(Fineflow("/bin/false"), options, executor), stream


def record(tmp: Path) -> dict:
    state = json.loads((tmp / "studies" / "loop.json").read_text())
    return {j["label"]: j for j in state["jobs"]}


def finished_lines(text: str) -> list[str]:
    return [line.split()[1] for line in text.splitlines() if line.startswith("pipeline: ") and "/core " in line]


def test_a_failed_job_and_jobs_ending_out_of_order(tmp_path):
    jobs = jobs_of(tmp_path, ["a", "b", "c", "d"])
    # b (submitted second) ends before a, c fails, d ends last
    executor = FakeExecutor([{}, {"b": "done"}, {"c": "failed"}, {"a": "done"}, {"d": "done"}])
    runner, stream = runner_of(tmp_path, executor)
    runner.run(jobs)
    assert executor.submitted == ["a", "b", "c", "d"], "every job submitted once, in order"
    assert executor.most_active == 2, "never more than the executor's slots at once"
    assert executor.opened and executor.closed and executor.cancelled == 0
    assert [j.status for j in jobs] == ["done", "done", "failed", "done"]
    text = stream.getvalue()
    assert finished_lines(text) == ["b/core", "c/core", "a/core", "d/core"], text
    assert "pipeline: c/core failed (1s): fake failure" in text
    assert "pipeline: 0/4 done (0 reused, 0 failed), 2 running, 2 left; elapsed" in text, text
    assert "  a/core: starting" in text
    rec = record(tmp_path)
    assert {k: v["status"] for k, v in rec.items()} == {"a": "done", "b": "done", "c": "failed", "d": "done"}
    assert rec["c"]["error"] == "fake failure" and rec["a"]["wall_seconds"] == 1.0
    assert not runner.stopping


def test_an_interruption_cancels_the_running_jobs_and_leaves_them_to_run_again(tmp_path):
    jobs = jobs_of(tmp_path, ["a", "b", "c", "d"])
    executor = FakeExecutor([{}, {"a": "done"}], interrupt_at=3)
    runner, stream = runner_of(tmp_path, executor)
    before = signal.getsignal(signal.SIGINT)
    runner.run(jobs)
    assert signal.getsignal(signal.SIGINT) is before, "the loop puts the handlers back"
    assert runner.stopping and executor.cancelled == 1
    assert executor.submitted == ["a", "b", "c"], "nothing is submitted after the interruption"
    assert [j.status for j in jobs] == ["done", "pending", "pending", "pending"]
    assert all(j.error is None for j in jobs[1:])
    text = stream.getvalue()
    assert "pipeline: SIGINT: stopping; run the same command again to resume" in text
    assert finished_lines(text) == ["a/core"], "a job cut off is not reported as ended"
    assert {k: v["status"] for k, v in record(tmp_path).items()} == {"a": "done", "b": "pending", "c": "pending",
                                                                      "d": "pending"}
    # the next invocation runs what is left
    again = jobs_of(tmp_path, ["a", "b", "c", "d"])
    executor = FakeExecutor([{"b": "done", "c": "done"}, {"d": "done"}], settles={"a"})
    runner, _ = runner_of(tmp_path, executor)
    runner.run(again)
    assert executor.submitted == ["b", "c", "d"] and [j.status for j in again] == ["reused", "done", "done", "done"]


def test_skip_failed_keeps_an_earlier_failure_and_a_retry_runs_it(tmp_path):
    first = jobs_of(tmp_path, ["a", "b"])
    runner, _ = runner_of(tmp_path, FakeExecutor([{"a": "failed", "b": "done"}]))
    runner.run(first)
    executor = FakeExecutor([{}])
    runner, stream = runner_of(tmp_path, executor, retry_failed=False)
    skipped = jobs_of(tmp_path, ["a"])
    runner.run(skipped)
    assert executor.submitted == [] and skipped[0].status == "failed"
    assert skipped[0].error == "failed in an earlier invocation (not retried: --skip-failed)"
    assert record(tmp_path)["b"]["status"] == "done", "a job this invocation does not plan is kept"
    executor = FakeExecutor([{"a": "done"}])
    runner, _ = runner_of(tmp_path, executor)
    retried = jobs_of(tmp_path, ["a"])
    runner.run(retried)
    assert executor.submitted == ["a"] and retried[0].status == "done"


def test_a_job_refused_before_running_is_not_submitted(tmp_path):
    jobs = jobs_of(tmp_path, ["a", "b"])
    jobs[0].status, jobs[0].error = "failed", "refused by fineflow case"
    executor = FakeExecutor([{"b": "done"}])
    runner, _ = runner_of(tmp_path, executor)
    runner.run(jobs)
    assert executor.submitted == ["b"]
    assert record(tmp_path)["a"]["error"] == "refused by fineflow case"


if __name__ == "__main__":
    raise SystemExit(pytest.main([__file__, "-q"]))
