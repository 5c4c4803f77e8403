"""The study's command line and record: every option's help names what it does and its default;
the study record keeps every job across `--only` invocations into one runs folder; each case's
run folder has a link named by its label; `pipeline status` lists the jobs (done, failed with the
first line of the error, running, left) with their cost."""
import argparse
import json
import os
import subprocess

from conftest import REPO, fake_study, pipeline, state
from pipeline.__main__ import build_parser, status_lines
from pipeline import cost


def test_every_option_says_what_it_does_and_its_default():
    parser = build_parser()
    commands = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices
    assert {"study", "status", "report", "drift", "drift-reference", "compare"} <= set(commands)
    missing = []
    for name, sub in commands.items():
        for action in sub._actions:
            if isinstance(action, argparse._HelpAction) or action.help == argparse.SUPPRESS:
                continue
            text = action.help or ""
            if len(text) < 12 or not any(w in text for w in ("default", "required")):
                missing.append(f"{name} {'/'.join(action.option_strings) or action.dest}: {text!r}")
    assert not missing, "options without what they do or their default:\n" + "\n".join(missing)
    study = commands["study"].format_help()
    for option in ("--scale", "--solver", "--progress-seconds", "--no-report"):
        assert option in study
    assert "the study: paper" in study and "(default quick;" in study and "(default 10)" in study


def test_every_command_has_a_description_and_docs_list_every_option():
    """docs/pipeline.md's "Commands" block names every option of every command (so a new option
    cannot be left out of the documentation), and every command's --help opens with what it does."""
    import re
    parser = build_parser()
    commands = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices
    block = (REPO / "docs" / "pipeline.md").read_text().split("## Commands", 1)[1].split("COMMAND --help", 1)[0]
    listed, current = {}, None
    for line in block.splitlines():
        m = re.match(r"\s+python3 -m pipeline (\S+)", line)
        current = m.group(1) if m else current
        if current:
            listed[current] = listed.get(current, "") + line + "\n"
    missing = []
    for name, sub in commands.items():
        if not sub.description:
            missing.append(f"{name}: no description")
        for action in sub._actions:
            if isinstance(action, argparse._HelpAction) or action.help == argparse.SUPPRESS:
                continue
            for option in action.option_strings:
                if option.startswith("--") and not re.search(re.escape(option) + r"\b", listed.get(name, "")):
                    missing.append(f"{name} {option}: not in docs/pipeline.md's Commands")
    assert not missing, "\n".join(missing)


def test_the_record_keeps_every_job_across_only_runs_and_status_lists_them(fineflow, tmp_path):
    first = fake_study(fineflow, tmp_path, "escape", 1)
    assert first.returncode == 0, first.stderr
    second = fake_study(fineflow, tmp_path, "tapoff", 1, FAKE_FAIL="tapoff-pdb-smoke-s1")
    assert second.returncode == 1, second.stderr
    jobs = {j["label"]: j for j in state(tmp_path)["jobs"]}
    assert set(jobs) == {"escape-smoke", "tapoff-pda-smoke-s1", "tapoff-pdb-smoke-s1", "tapoff-pdc-smoke-s1"}, \
        "the escape job of the first invocation is kept beside the tap-off jobs of the second"
    assert jobs["escape-smoke"]["status"] == "done" and jobs["tapoff-pdb-smoke-s1"]["status"] == "failed"
    # a link named by the label beside each case's run folder
    runs = tmp_path / "runs"
    for label, job in jobs.items():
        assert os.readlink(runs / label) == job["case_id"]
        assert (runs / label / "core" / "run.json").is_file()
    # the first invocation again: its job is reused, the tap-off jobs stay as they were
    again = fake_study(fineflow, tmp_path, "escape", 1)
    assert again.returncode == 0, again.stderr
    jobs = {j["label"]: j for j in state(tmp_path)["jobs"]}
    assert jobs["escape-smoke"]["status"] == "reused" and jobs["tapoff-pdb-smoke-s1"]["status"] == "failed"
    out = pipeline(["status", "--runs", runs], cwd=REPO, check_rc=0).stdout
    assert "3 done, 1 failed, 0 running, 0 left of 4 jobs" in out, out
    failed = next(l for l in out.splitlines() if "tapoff-pdb-smoke-s1" in l)
    assert failed.split()[0] == "failed" and failed.rstrip().endswith("fake failure for the test")
    assert any(l.split()[:2] == ["done", "escape-smoke"] and "wall (reused" in l for l in out.splitlines())
    assert pipeline(["status", "paper-quick", "--runs", runs], cwd=REPO).returncode == 1


def test_status_groups_the_jobs_and_gives_their_cost(tmp_path):
    log = tmp_path / "core.log"
    log.write_text("[deposition] step 500/1000 (50.0%) t=0.001 s\n")
    dead = subprocess.Popen(["true"])
    dead.wait()  # a pid that is gone (a pipeline killed outright)
    base = {"solver": "core", "case_id": "abc", "threads": 1, "code_version": "v2"}
    record = {"study": "paper-smoke", "code_version": "v2", "updated": "2026-12-22T00:00:00Z", "jobs": [
        dict(base, label="a-done", status="done", wall_seconds=65.0),
        dict(base, label="b-failed", status="failed", wall_seconds=2.0, error="run.json: bad thing\nsecond line"),
        dict(base, label="c-running", status="running", host=os.uname().nodename, pid=os.getpid(),
             started="2026-12-22T00:00:00Z", log=str(log), particle_steps=5e6),
        dict(base, label="d-killed", status="running", host=os.uname().nodename, pid=dead.pid, particle_steps=5e6),
        dict(base, label="e-pending", status="pending", particle_steps=2.5e8),
        dict(base, label="f-old", status="done", wall_seconds=1.0, code_version="v1")]}
    lines = status_lines(record, tmp_path / "paper-smoke.json")
    # a record without the phases' budgets (written before they were kept): every phase at its
    # whole budget, at the measured throughput (pipeline/cost.py); 5e6 + 5e6 + 2.5e8 particle-steps
    left = (5e6 + 5e6 + 2.5e8) / cost.measured_throughput("core", None)
    assert lines[1].startswith(f"  2 done, 1 failed, 1 running, 2 left of 6 jobs; 1 min of wall time run, "
                               f"about {cost.format_duration(left)} left")
    by = {l.split()[1]: l for l in lines[2:]}
    assert by["a-done"].split()[0] == "done" and by["a-done"].endswith("1 min wall")
    assert by["b-failed"].endswith("2 s wall: run.json: bad thing"), "the error's first line only"
    one = cost.format_duration(5e6 / cost.measured_throughput("core", None))
    assert by["c-running"].split()[0] == "running" and f"since 2026-12-22T00:00:00Z, deposition 50%; est. {one}" in by["c-running"]
    assert by["d-killed"].split()[0] == "left" and "(interrupted: its pipeline is gone)" in by["d-killed"]
    pending = cost.format_duration(2.5e8 / cost.measured_throughput("core", None))
    assert by["e-pending"].endswith(f"est. {pending} (2.5e+08 particle-steps)")
    assert by["f-old"].endswith("[code version v1]"), "a job of another code version is marked"
    order = [l.split()[0] for l in lines[2:]]
    assert order == sorted(order, key=["done", "failed", "running", "left"].index)


def test_a_dead_pipelines_running_job_is_left_when_the_record_is_merged(fineflow, tmp_path):
    """A job the record says is running, planned by an invocation killed outright, becomes
    pending when another invocation rewrites the record."""
    dead = subprocess.Popen(["true"])
    dead.wait()
    studies = tmp_path / "runs" / "studies"
    studies.mkdir(parents=True)
    (studies / "paper-smoke.json").write_text(json.dumps({"study": "paper-smoke", "code_version": "fake-v1", "jobs": [
        {"label": "x-killed", "solver": "core", "status": "running", "host": os.uname().nodename, "pid": dead.pid}]}))
    done = fake_study(fineflow, tmp_path, "escape", 1)
    assert done.returncode == 0, done.stderr
    jobs = {j["label"]: j for j in state(tmp_path)["jobs"]}
    assert jobs["x-killed"]["status"] == "pending" and "pid" not in jobs["x-killed"]
    assert jobs["x-killed"]["code_version"] == "fake-v1" and jobs["escape-smoke"]["status"] == "done"


def test_a_command_piped_into_head_exits_quietly(tmp_path):
    """`pipeline status | head`: the reader goes away before the output ends; the command stops
    without a traceback and exits 141 (128 + SIGPIPE, as a shell tool killed by it)."""
    studies = tmp_path / "runs" / "studies"
    studies.mkdir(parents=True)
    # more than a pipe's buffer (64 KiB), so the writes fail while it prints, not only at exit
    jobs = [{"label": f"job-{i}", "solver": "core", "case_id": "abc", "status": "pending", "particle_steps": 1e6}
            for i in range(2000)]
    (studies / "paper-smoke.json").write_text(json.dumps({"study": "paper-smoke", "code_version": "v", "jobs": jobs}))
    proc = subprocess.Popen(["/usr/bin/python3", "-m", "pipeline", "status", "--runs", str(tmp_path / "runs")],
                            cwd=REPO, env=dict(os.environ, PYTHONPATH=str(REPO)),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stdout.readline().startswith("study paper-smoke")
    proc.stdout.close()  # as head does after its lines
    err = proc.stderr.read()
    assert proc.wait(timeout=60) == 141, err
    assert err == "", "nothing on stderr: no BrokenPipeError traceback"
    # a reader gone before anything is written: what is still buffered fails as it exits
    for args in (["status", "--runs", str(tmp_path / "runs")], ["study", "--help"]):
        read_end, write_end = os.pipe()
        os.close(read_end)
        done = subprocess.run(["/usr/bin/python3", "-m", "pipeline", *args], cwd=REPO,
                              env=dict(os.environ, PYTHONPATH=str(REPO)), stdout=write_end, stderr=subprocess.PIPE,
                              text=True, timeout=60)
        os.close(write_end)
        assert (done.returncode, done.stderr) == (141, ""), f"{args}: exit {done.returncode}\n{done.stderr}"
