"""The cross-code study (`pipeline study crosscode`, docs/pipeline.md): which cases it expands
to, and that `--solver both` on it runs every case in both solvers, ingests them and writes the
comparison pairing each case's core and YADE runs (fake solvers: fake_fineflow.py, fake_yade.py)."""
import json
import re
import sqlite3
from collections import Counter

import pytest

from conftest import FAKE, FAKE_YADE, REPO, fake_env, pipeline, runs_logged
from pipeline import sweeps
from pipeline.db import load_runs
from pipeline.solvers import Fineflow, same_code_version

VISCEL = {"profile": "yade_viscel", "rolling": "none", "adhesion": "none"}


def test_crosscode_expands_to_the_issue_cases():
    cases = sweeps.crosscode_study("quick", seeds=2)
    assert Counter(c.sweep for c in cases) == {s: 2 for s in sweeps.CROSSCODE_SWEEPS}
    assert len({c.label for c in cases}) == len(cases)
    paper_labels = {c.label for s in sweeps.SCALES for c in sweeps.paper_study(s, 2)}
    assert not paper_labels & {c.label for c in cases}, "case files share RUNS/cases/ with the paper study"
    for c in cases:
        d = c.document
        assert c.seed == d["seed"] and d["name"].split()[0] == "crosscode"
        if c.sweep == "paper_spreading":
            assert d["scale"] == "smoke" and d["model"] == {"profile": "paper"}
            assert d["case_type"] == "spreading" and d["fine_fraction"] == 0.0
            assert d["spreading"] == {"stages": 2, "stage_spacing": "50 um", "max_travel": "150 um"}
            assert d["deposition"] == {"max_time": "4 ms"}
        else:
            assert d["scale"] == "quick" and d["model"] == VISCEL
        if c.sweep == "viscel_deposition":
            assert d["case_type"] == "spreading" and d["spreading"] == {"stop_after_deposition": True}
            assert d["fine_fraction"] == pytest.approx(0.04, abs=1e-15) and d["deposition"] == {"max_time": "50 ms"}
        if c.sweep == "viscel_spreading":
            assert d["case_type"] == "spreading" and d["fine_fraction"] == 0.0
            assert "spreading" not in d and "deposition" not in d, "the full quick spreading: no shortening"
        if c.sweep == "viscel_repose":
            assert d["case_type"] == "repose" and d["deposition"] == {"max_time": "20 ms"}
    # the paper-profile spreading stays at smoke scale whatever --scale says
    assert {c.document["scale"] for c in sweeps.crosscode_study("paper", 1)} == {"paper", "smoke"}
    assert [c.sweep for c in sweeps.crosscode_study("smoke", 1, ["viscel_repose"])] == ["viscel_repose"]
    with pytest.raises(ValueError, match=r"--only: is 'repose', allowed viscel_deposition"):
        sweeps.crosscode_study("quick", 1, ["repose"])
    with pytest.raises(ValueError, match="--seeds"):
        sweeps.crosscode_study("quick", 0)


def test_the_bed_sweeps_run_only_when_named_and_are_the_whole_case():
    """Where the bed is made: the paper model's whole spreading case at the study's scale, with
    and without vdW, never in the default cross-code study (each YADE run takes hours)."""
    assert not set(sweeps.CROSSCODE_BED_SWEEPS) & {c.sweep for c in sweeps.crosscode_study("quick", 1)}
    cases = sweeps.crosscode_study("quick", 4, ["paper_novdw_spreading", "paper_vdw_spreading"])
    assert Counter(c.sweep for c in cases) == {"paper_novdw_spreading": 4, "paper_vdw_spreading": 4}
    for c in cases:
        d = c.document
        assert d["scale"] == "quick" and d["case_type"] == "spreading" and d["fine_fraction"] == 0.0
        assert "spreading" not in d and "deposition" not in d, "the whole case: no shortening"
        assert d["model"] == ({"profile": "paper", "adhesion": "none"} if c.sweep == "paper_novdw_spreading"
                              else {"profile": "paper"})
    assert len({c.label for c in cases}) == 8


def test_the_smoke_points_are_the_paper_studys_own_cases_renamed():
    """The paper model's whole smoke cases where the paper's contrasts are: the same keys as the
    paper study's cases (Psi 0 and 3.8%; the fine powder's repose at z0 0.5 and 1.0 nm), with
    the profile written out and a cross-code name."""
    cases = sweeps.crosscode_study("quick", 3, list(sweeps.CROSSCODE_SMOKE_POINTS))
    paper = {c.label: c.document for c in sweeps.paper_study("smoke", 3, ["spreading", "repose_fines"])}
    assert Counter((c.sweep, c.value) for c in cases) == {("paper_smoke_spreading", 0.0): 3, ("paper_smoke_spreading", 3.8): 3,
                                                           ("paper_smoke_repose", 0.5): 3, ("paper_smoke_repose", 1.0): 3}
    for c in cases:
        own = paper[c.label.replace("crosscode-paper_smoke_spreading-", "spreading-")
                    .replace("crosscode-paper_smoke_repose-", "repose-")]
        d = dict(c.document)
        assert d.pop("model") == {"profile": "paper"} and d.pop("name").startswith("crosscode paper smoke ")
        assert d == {k: v for k, v in own.items() if k != "name"}


def test_the_solver_accepts_every_case_and_its_canonical_form_names_the_sweep(fineflow, tmp_path):
    """Each document is a valid case file (the real `fineflow case`); its canonical form (all the
    database keeps) maps back to its cross-code sweep, never to a paper sweep; and the keys that
    set each run's stages are as intended."""
    ff = Fineflow(fineflow)
    named_only = [*sweeps.CROSSCODE_BED_SWEEPS, *sweeps.CROSSCODE_SMOKE_POINTS]
    for c in sweeps.crosscode_study("quick", 1, [*sweeps.CROSSCODE_SWEEPS, *named_only]):
        path = tmp_path / f"{c.label}.json"
        path.write_text(json.dumps(c.document))
        canon = ff.case_info(path)["canonical"]
        assert sweeps.sweep_of_canonical(canon) == c.sweep
        if c.sweep in named_only:
            assert canon["model"]["profile"] == "paper" and canon["model"]["rolling"] == "spring_slider"
            assert (canon["model"]["adhesion"] == "none") == (c.sweep == "paper_novdw_spreading")
            continue
        if c.sweep != "viscel_repose":
            stages = canon["spreading"]
            # stages: inserted, deposited (the deposition stops there), blade_1..N, final
            assert stages["stop_after_deposition"] == (c.sweep == "viscel_deposition")
            assert stages["stages"] == (2 if c.sweep == "paper_spreading" else 6)
        expect_rolling = "spring_slider" if c.sweep == "paper_spreading" else "none"
        assert canon["model"]["rolling"] == expect_rolling
    # a yade_viscel case that is not a cross-code one belongs to no paper sweep either
    assert sweeps.sweep_of_canonical({"case_type": "spreading", "model": {"profile": "yade_viscel"}}) is None
    assert sweeps.sweep_of_canonical({"case_type": "spreading", "model": {"profile": "paper"}}) == "spreading"


def test_code_versions_differing_in_hash_abbreviation_are_the_same():
    assert same_code_version("25dadbcc016f", "25dadbc")
    assert same_code_version("25dadbc", "25dadbcc016f-dirty") is False
    assert same_code_version("v1.0-3-gabcdef123456-dirty", "v1.0-3-gabcdef1-dirty")
    assert not same_code_version("v1.0-3-gabcdef123456", "v1.0-4-gabcdef1")
    assert not same_code_version("25dadbcc016f", "25dadbd")
    assert same_code_version("fake-v1", "fake-v1") and not same_code_version("fake-v1", "fake-v2")


SEEDS = 1
CORE_VERSION, YADE_VERSION = "0123456789ab", "0123456"  # run_case.py's `git describe` abbreviates less


def _study(fineflow, tmp, report: bool):
    args = ["study", "crosscode", "--seeds", SEEDS, "--solver", "both", "--fineflow", FAKE, "--yade", FAKE_YADE,
            "--db", tmp / "study.db", "--runs", tmp / "runs", "--report", tmp / "report", "--code-version", CORE_VERSION,
            "--progress-seconds", "0.5", "--threads", "1", "--workers", "2"] + ([] if report else ["--no-report"])
    return pipeline(args, cwd=REPO, env=fake_env(fineflow, tmp, CORE_VERSION, FAKE_YADE_CODE_VERSION=YADE_VERSION))


def test_both_solvers_run_every_case_and_the_report_pairs_them(fineflow, tmp_path):
    done = _study(fineflow, tmp_path, report=True)
    assert done.returncode == 0, done.stderr
    assert "8 ran, 0 already complete, 0 failed" in done.stderr
    assert "warning" not in done.stderr, "yade's shorter code version is the same version: no stale-binary warning"
    runs = load_runs(tmp_path / "study.db")
    assert Counter((r.sweep, r.solver) for r in runs) == {(s, v): SEEDS for s in sweeps.CROSSCODE_SWEEPS for v in ("core", "yade")}
    assert {r.code_version for r in runs if r.solver == "yade"} == {YADE_VERSION}
    con = sqlite3.connect(tmp_path / "study.db")
    assert con.execute("SELECT count(DISTINCT case_id) FROM runs").fetchone()[0] == 4
    con.close()

    report = (tmp_path / "report" / "report.md").read_text()
    assert "No comparison with the paper" in report and "## Figures" not in report, "not the paper's cases"
    md = (tmp_path / "report" / "compare.md").read_text()
    assert md.startswith("# Core against YADE\n\n4 points run by both solvers")
    metrics_table, throughput = md.split("## Throughput")
    points = {"crosscode viscel deposition Psi=4% (quick)", "crosscode viscel spreading Psi=0% (quick)",
              "crosscode viscel repose (quick)", "crosscode paper spreading Psi=0% (smoke)"}
    rows = [l.split(" | ") for l in metrics_table.splitlines() if l.startswith("| crosscode")]
    assert {r[0][2:] for r in rows} == points
    assert len(rows) == 4 * 15, "every metric of the fake, per point"
    # the fake gives a case's core and YADE runs the same values: a pairing by case id shows a
    # zero difference everywhere (a pairing across cases would not); one seed per solver: the
    # two codes' runs are different trajectories, so nothing is judged
    for r in rows:
        if "undefined" not in r[-1]:
            assert float(r[6]) == 0.0 and r[8] == "n/a" and "one seed: not judged" in r[9], r
    speed = [l for l in throughput.splitlines() if l.startswith("| crosscode")]
    assert len(speed) == 4 and all(re.search(r"\| 1 \|$", l) for l in speed), speed

    # resume: every run is complete, YADE's included (its code version is the same one)
    before = len(runs_logged(tmp_path))
    again = _study(fineflow, tmp_path, report=False)
    assert again.returncode == 0 and "0 ran, 8 already complete, 0 failed" in again.stderr, again.stderr
    assert len(runs_logged(tmp_path)) == before


def test_the_headline_table_judges_on_seed_statistics_and_counts_against_chance():
    """The report's cross-code table (pipeline/compare.py, headline_lines): hand-made rows whose
    verdicts are known: a difference outside its Welch interval disagrees, one seed is not
    judged, a metric absent from HEADLINE is counted but not listed."""
    from pipeline.compare import Row, headline_lines
    from pipeline.stats import difference, estimate

    def row(metric, stage, core, yade):
        c, y = estimate(core), estimate(yade)
        d, hw = difference(c, y)
        return Row("p", metric, stage, "1", c, y, d, hw, None if hw is None else abs(d) <= hw, "b")

    rows = [row("psi", "final", [0.47, 0.48, 0.49], [0.47, 0.485, 0.49]),   # agree
            row("xi", "final", [0.50, 0.51, 0.52], [0.60, 0.61, 0.62]),      # 0.10 apart, interval ~0.03
            row("coverage", "final", [0.9], [0.95]),                          # one seed each
            row("gamma_f", "final", [1.0, 2.0], [1.1, 2.1])]                  # not a headline metric
    lines = headline_lines(rows)
    table = {line.split(" | ")[1]: line for line in lines if line.startswith("| p |")}
    assert set(table) == {"psi", "xi", "coverage"}
    assert "| agree |" in table["psi"] and "| **disagree** |" in table["xi"] and "| not judged |" in table["coverage"]
    assert difference(estimate([0.50, 0.51, 0.52]), estimate([0.60, 0.61, 0.62]))[1] < 0.05
    assert lines[-1] == "Of all 3 values judged on seed statistics, 1 disagree; at 95% about 0 would by chance alone."
    assert headline_lines([]) == []
