"""What a study costs before it runs (pipeline/cost.py): the estimate, calibrated on the runs
kept under data/reference/, lands within 30% of their measured wall time; the dry run counts only
what is left; the progress line gives the whole study's ETA."""
import re
import time
from pathlib import Path

import pytest

from conftest import FAKE, REPO, fake_study, pipeline
from pipeline import cost
from pipeline.local import LocalPool
from pipeline.runner import Job, Options, Runner
from pipeline.solvers import Fineflow
from pipeline.sweeps import CaseSpec


@pytest.fixture(scope="module")
def kept(fineflow):
    return cost.kept_runs(Fineflow(fineflow))


def test_the_estimate_of_the_kept_runs_lands_within_30_percent_of_their_wall_time(kept):
    sets = {r["set"] for r in kept}
    assert {"paper_scale", "variants", "crosscode"} <= sets and len(kept) >= 40, sets
    for name in sorted(sets) + [None]:
        runs = [r for r in kept if name in (None, r["set"])]
        measured = sum(r["wall_seconds"] for r in runs)
        estimate = sum(cost.estimate_kept(r) for r in runs)
        assert estimate == pytest.approx(measured, rel=0.30), f"{name or 'all kept runs'}: {estimate:.0f} s against {measured:.0f} s"


def test_the_figures_are_what_the_kept_runs_give(kept):
    """BUDGET_SHARE and MEASURED_THROUGHPUT are calibrate()'s on the kept runs (to 2%): keep a
    run, and `python3 -m pipeline.cost` says what they become."""
    c = cost.calibrate(kept)
    assert set(c["share"]) == set(cost.BUDGET_SHARE)
    for key, share in c["share"].items():
        assert cost.BUDGET_SHARE[key] == pytest.approx(share, rel=0.02), key
    assert set(c["throughput"]) == set(cost.MEASURED_THROUGHPUT)
    for key, rate in c["throughput"].items():
        assert cost.MEASURED_THROUGHPUT[key] == pytest.approx(rate, rel=0.02), key
    # runs end early: a spreading run used well under its budget, a settling phase less still
    assert 0.0 < cost.BUDGET_SHARE[("paper", "deposition")] < cost.BUDGET_SHARE[("paper", "spreading")] < 1.0


def test_steps_by_phase_come_from_the_record_and_unmeasured_phases_count_whole():
    run = {"steps": 1000, "deposition": {"pile": {"steps": 300, "settled": True}}}
    assert cost.steps_used(run, {"deposition": 3000, "spreading": 4000}) == {"deposition": 300, "spreading": 700}
    assert cost.steps_used({"steps": 10, "deposition": {"fill": {"steps": 4}}},
                           {"fill": 9, "heap": 9, "lift": 9}) is None, "two phases without their steps"
    expected, unmeasured = cost.expected_particle_steps({"deposition": 1000, "spreading": 2000}, 10, "paper")
    assert expected == pytest.approx(10 * (1000 * cost.BUDGET_SHARE[("paper", "deposition")] +
                                           2000 * cost.BUDGET_SHARE[("paper", "spreading")]))
    assert unmeasured == 0.0
    # a repose: fill and heap settle as a deposition does; the lift is no kept run's, so whole
    expected, unmeasured = cost.expected_particle_steps({"fill": 100, "heap": 100, "lift": 50}, 2, "paper")
    assert unmeasured == 2 * 50
    assert expected == pytest.approx(2 * 200 * cost.BUDGET_SHARE[("paper", "deposition")] + 100)
    assert cost.expected_particle_steps(None, 5, "paper") is None
    assert not cost.whole_record({"status": "completed", "resumed_from_step": 5}), "the last segment's only"
    assert cost.whole_record({"status": "completed", "resumed_from_step": 5, "segments": [{}, {}]})


def _job(label, status, phases, particles=1000, wall=None):
    spec = CaseSpec(label=label, sweep="s", parameter="psi", value=0.0, seed=1, document={})
    j = Job(spec, "core", Path("/nonexistent"), "id", Path("/nonexistent"), Path("/nonexistent.log"),
            status=status, particles=particles, phase_steps=phases, profile="paper")
    j.wall_seconds = wall
    return j


def test_the_eta_is_the_whole_studys_from_the_estimates_corrected_by_what_ran(tmp_path):
    runner = Runner(Fineflow("/bin/false"), Options(runs=tmp_path, db=tmp_path / "x.db", study="s", workers=2), LocalPool())
    phases = {"deposition": 100000, "spreading": 300000}
    one = cost.estimate_seconds(phases, 1000, "paper", "core", 1)[0]
    jobs = [_job(f"j{k}", "pending", phases) for k in range(4)]
    assert runner.eta(jobs) == pytest.approx(4 * one / 2), "before any ran: the estimates over the workers"
    jobs[0].status, jobs[0].wall_seconds = "done", 2 * one  # ran twice as long as estimated
    assert runner.eta(jobs) == pytest.approx(3 * 2 * one / 2)
    jobs[1].status, jobs[1].started = "running", time.monotonic() - one
    assert runner.eta(jobs) == pytest.approx((one + 2 * 2 * one) / 2, rel=1e-3), "less what a running job ran"
    big = _job("big", "pending", {"deposition": 100 * phases["deposition"]})
    assert runner.eta([big]) == pytest.approx(cost.estimate_seconds(big.phase_steps, 1000, "paper", "core", 1)[0]), \
        "never less than the longest job"


def _total(done):
    return done.stdout.splitlines()[-1]


def test_the_dry_run_marks_completed_runs_done_and_counts_what_is_left(fineflow, tmp_path):
    args = ["study", "paper", "--scale", "smoke", "--seeds", "1", "--only", "escape,tapoff", "--dry-run",
            "--fineflow", FAKE, "--code-version", "fake-v1", "--runs", tmp_path / "runs", "--db", tmp_path / "study.db",
            "--threads", "1", "--workers", "2"]
    from conftest import fake_env
    env = fake_env(fineflow, tmp_path)
    before = pipeline(args, cwd=REPO, env=env, check_rc=0)
    assert re.match(r"total: 4 runs, 0 done \(0 s of wall time\), 4 left: ", _total(before)), _total(before)
    rows = before.stdout.splitlines()[1:-1]
    assert len(rows) == 4 and not any("done" in r for r in rows)
    hours_before = float(re.search(r"(\S+) core-hours estimated", _total(before))[1])

    assert fake_study(fineflow, tmp_path, "escape", 1).returncode == 0
    after = pipeline(args, cwd=REPO, env=env, check_rc=0)
    rows = {r.split()[2]: r for r in after.stdout.splitlines()[1:-1]}
    assert re.search(r"done \(\d+ s\)$", rows["escape-smoke"]), rows["escape-smoke"]
    assert sum("done" in r for r in rows.values()) == 1
    assert re.match(r"total: 4 runs, 1 done \(\d+ s of wall time\), 3 left: ", _total(after)), _total(after)
    assert float(re.search(r"(\S+) core-hours estimated", _total(after))[1]) < hours_before
