"""The main job (scripts/run-main: `study main`, the paper study's cases at pipeline/sweeps.py's
MAIN_POINTS): its default, run as scripts/run-main runs it but through the fake solver, gives
every headline claim of the comparison (pipeline/analysis.py, the rows marked `headline`) a
judgement on an interval, never "not run" nor "one seed", and its dry run estimates at most 3 h
on its 2 workers (pipeline/cost.py). About 20 s of CPU (`fineflow case` of 34 quick cases, twice, and
their ingests)."""
import re
import shlex

import pytest

from conftest import FAKE, REPO, fake_env, pipeline
from pipeline import analysis, db, sweeps
from pipeline.points import sweep_x

WALL_HOURS = 3.0  # what README promises of the main job on 2 cores


def main_job_args() -> list[str]:
    """The study's arguments in scripts/run-main's exec line, less the user's "$@"."""
    lines = [line for line in (REPO / "scripts" / "run-main").read_text().splitlines()
             if line.startswith("exec /usr/bin/python3 -m pipeline ")]
    assert len(lines) == 1, "scripts/run-main runs the study in one exec line"
    words = shlex.split(lines[0])
    assert words[-1] == "$@"
    return words[4:-1]


def headline_gaps(rows: list[analysis.Comparison]) -> list[str]:
    """What keeps each headline row from a judgement on intervals: not run, a 'one seed' basis,
    a point of fewer than 2 seeds, no point at all."""
    gaps = []
    for c in rows:
        if c.verdict == analysis.NOT_RUN:
            gaps.append(f"{c.quantity}: not run ({c.basis})")
        elif "one seed" in c.basis:
            gaps.append(f"{c.quantity}: {c.basis}")
        elif not c.points:
            gaps.append(f"{c.quantity}: no point judged ({c.basis})")
        gaps += [f"{c.quantity}: the point at {p.x} has {p.estimate.n} seed(s)" for p in c.points if p.estimate.n < 2]
    return gaps


@pytest.fixture(scope="module")
def main_job(fineflow, tmp_path_factory):
    """The main job's default through the fake solver: (its dry run's total line, its runs)."""
    tmp = tmp_path_factory.mktemp("main")
    args = main_job_args() + ["--fineflow", FAKE, "--db", tmp / "study.db", "--runs", tmp / "runs",
                              "--code-version", "fake-v1", "--progress-seconds", "5", "--no-report"]
    done = pipeline(args, cwd=REPO, env=fake_env(fineflow, tmp), check_rc=0)
    # the study says the dry run's total before it starts (nothing is done yet)
    total = [line for line in done.stderr.splitlines() if line.startswith("total: ")]
    study = f"{args[1]}-{args[args.index('--scale') + 1]}"
    return total, analysis.select_runs(db.load_runs(tmp / "study.db", study=study))


def test_the_main_job_runs_the_main_study_at_quick_scale_on_two_workers():
    args = main_job_args()
    assert args[:2] == ["study", "main"] and args[args.index("--scale") + 1] == "quick"
    assert args[args.index("--workers") + 1] == "2" and "--seeds" not in args  # the study's own default, 3


def test_every_headline_row_is_judged_on_intervals(main_job):
    _, runs = main_job
    rows = [c for row, c in zip(analysis.ROWS, analysis.comparison_table(runs)) if row.headline]
    names = " | ".join(c.quantity for c in rows)
    for claim in ("psi (", "psi change at the optimum", "xi (", "xi change at the optimum", "gamma_f (",
                  "gamma_f at the transition", "gamma_e (", "gamma_e at the transition", "Rbar_eq at Psi = 0",
                  "Rbar_eq trend", "repose baseline", "repose fines"):
        assert claim in names, f"{claim!r} is no longer a headline row: {names}"
    assert headline_gaps(rows) == []


def test_the_check_fails_on_a_missing_seed_or_point(main_job):
    """The check above can fail: one seed left at the optimum, or no repose run at 1.0 nm."""
    _, runs = main_job
    one_seed = [r for r in runs if not (r.sweep == "spreading" and sweep_x(r) == 1.5 and r.seed > 1)]
    rows = {c.quantity: c for row, c in zip(analysis.ROWS, analysis.comparison_table(one_seed)) if row.headline}
    gaps = headline_gaps(list(rows.values()))
    assert any(g.startswith("psi change at the optimum (Fig. 13a): one seed") for g in gaps), gaps
    assert any(g.startswith("psi (Fig. 13a): the point at 1.5 has 1 seed(s)") for g in gaps), gaps
    no_1nm = [r for r in runs if not (r.sweep == "repose" and sweep_x(r) == 1.0)]
    rows = [c for row, c in zip(analysis.ROWS, analysis.comparison_table(no_1nm)) if row.headline]
    assert [g for g in headline_gaps(rows) if g.startswith("repose baseline")] == [
        "repose baseline, z0 0.5 vs 1.0 nm (Fig. 5): not run (no completed run at z0 = 1 nm)"]


def test_the_main_study_is_the_paper_studys_cases_at_fewer_points():
    """The same cases (labels, documents), so a later paper study reuses the main job's runs."""
    paper = {c.label: c.document for c in sweeps.paper_study("quick", 3)}
    main = sweeps.main_study("quick", 3)
    assert main and all(paper[c.label] == c.document for c in main)
    assert {c.sweep for c in main} == set(sweeps.MAIN_SWEEPS)
    assert len(sweeps.main_study("quick", 5)) == 5 * (len(main) - 1) // 3 + 1  # --seeds N: N a point, escape once


def test_the_dry_run_of_the_main_job_estimates_at_most_3_hours(main_job):
    (total,), _ = main_job
    hours = re.search(r"about ([0-9.]+) h of wall time on 2 worker", total)
    assert hours, total
    assert float(hours.group(1)) <= WALL_HOURS, total
