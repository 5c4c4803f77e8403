"""Report generation from a small database (filled through the fake solver, fake_fineflow.py),
and the seed statistics and comparison logic it rests on."""
import math
import re

import pytest

from conftest import FAKE_YADE, REPO, fake_study, pipeline
from pipeline import analysis, points, stats
from pipeline.db import Run, load_runs

FIGURES = ["fig05_repose", "fig08_adhered_sizes", "fig12_bed_views", "fig13_bed_quality", "fig14e_lambda",
           "fig15_projection_index", "fig16_force_energy_ratios", "fig17_ratios_along_travel", "fig18_req"]


def test_t_interval_matches_the_closed_form():
    e = stats.estimate([1.0, 2.0, 3.0])
    assert e.mean == 2.0 and e.std == 1.0
    assert e.half_width == pytest.approx(4.302652729911275 / math.sqrt(3), rel=1e-9)  # t(0.975, 2) = 4.30265 (tables)
    single = stats.estimate([5.0, None])
    assert single.n == 1 and single.half_width is None
    assert stats.estimate([None]) is None


def _run(psi, seed, psi_value):
    return Run(run_id=seed * 100 + int(psi * 10), case_id=f"{psi}-{seed}", case_type="spreading", case_name="s", seed=seed,
               scale="smoke", fine_fraction=psi / 100, z0=7e-10, canonical={"case_type": "spreading", "fine_fraction": psi / 100},
               sweep="spreading", solver="core", solver_version="x", code_version="v", commit="", dirty=False, build_type="",
               host="", threads=1, started="", ended="", wall_seconds=1.0, steps=1, particles=1,
               particle_steps_per_second=1.0, status="completed", error=None, run_dir="",
               metrics={("psi", "final"): (psi_value, "1", None)})


def test_comparison_finds_the_optimum_and_whether_it_stands_out_of_the_noise():
    shape = {0.0: 0.500, 1.0: 0.503, 1.5: 0.506, 2.0: 0.502, 3.0: 0.49, 4.0: 0.48}
    noisy = [_run(p, s, v + d) for p, v in shape.items() for s, d in ((1, -0.001), (2, 0.0), (3, 0.001))]
    rows = {r.quantity: r for r in analysis.comparison_table(noisy)}
    opt = rows["psi optimum (Fig. 13a)"]
    assert opt.agree is True and "1.5%" in opt.ours and "stands out of the seed noise" in opt.note
    wide = [_run(p, s, v + d) for p, v in shape.items() for s, d in ((1, -0.02), (2, 0.0), (3, 0.02))]
    assert "within the seed noise" in {r.quantity: r for r in analysis.comparison_table(wide)}["psi optimum (Fig. 13a)"].note
    change = rows["psi change at Psi = 3.8% (Fig. 13a)"]
    assert change.verdict == analysis.NOT_RUN and change.ours == "not run", "no run at 3.8%: said, not interpolated"
    assert change.basis == "no completed run at Psi = 3.8%"
    assert rows["psi (Fig. 13a)"].agree is False  # 0.48 is outside the paper's 49-53% axis


@pytest.fixture(scope="module")
def small_db(fineflow, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("report")
    done = fake_study(fineflow, tmp, "spreading,force_ratios,repose,tapoff", 2, report=True, FAKE_FAIL="tapoff-pdc-smoke-s2")
    # repose at smoke scale is refused by the case file today (cylinder too narrow): that failure
    # is reported too, so the study exits 1 either way
    assert done.returncode == 1, done.stderr
    return tmp


def test_report_has_provenance_comparison_figures_failures_and_cost(small_db):
    md = (small_db / "report" / "report.md").read_text()
    html = (small_db / "report" / "index.html").read_text()
    assert "code version `fake-v1`" in md and "solver core `fake-1`" in md
    table = [l for l in md.splitlines() if l.startswith("| ") and " | " in l]
    rows = {l.split(" | ")[0][2:]: l.rstrip(" |").split(" | ") for l in table}  # the detailed table's, which comes last
    header = next(l.rstrip(" |").split(" | ") for l in table if l.startswith("| quantity | paper | ours"))
    VERDICT = header.index("verdict")
    from pipeline import paper_scale
    assert rows["psi (Fig. 13a)"][header.index("paper scale (our reference runs)")] == \
        paper_scale.column(paper_scale.load(), ("psi", "final"))
    # the fake's psi is 0.505 + 0.004 Psi%: inside the paper's axis, rising (no optimum at 1.5%);
    # two seeds a point give wide intervals (t(0.975, 1) = 12.7), so the axis check cannot decide
    psi = rows["psi (Fig. 13a)"]
    assert psi[VERDICT] == "**reproduced**" or "leans towards the paper" in psi[header.index("note")]
    # its seed noise (0.003) is near the step between neighbouring points (0.002), so the
    # maximum lies somewhere in the upper half of the sweep, never near the paper's 1.5%
    optimum = rows["psi optimum (Fig. 13a)"]
    assert optimum[VERDICT] in ("**inconclusive**", "**not reproduced**")
    assert float(re.search(r"maximum at Psi = ([0-9.]+)%", optimum[2]).group(1)) >= 2.5
    assert rows["PI trend (Fig. 15)"][VERDICT] == "**reproduced**", "the fake's PI rises by 0.15 per % against a noise of 0.02"
    assert rows["Rbar_eq trend (Fig. 18b)"][VERDICT] == "**reproduced**"
    assert "tapoff-pdc-smoke-s2" in md or "tap-off pdc" in md
    assert "fake failure for the test" in md
    cost = md.split("## Cost of each case")[1]
    assert len(re.findall(r"^\| spreading Psi=", cost, re.M)) == 20
    for name in FIGURES:
        for ext in ("png", "svg"):
            path = small_db / "report" / "figures" / f"{name}.{ext}"
            assert path.stat().st_size > 2000, path
        assert f"figures/{name}.png" in html
    assert "<table>" in html and "could not be drawn" not in md
    # the verdict at paper scale, from the committed paper-scale runs (their gamma_f rises by
    # about 13 per % against a seed spread below 1), beside ours
    PAPER_SCALE = header.index("verdict at paper scale")
    assert rows["gamma_f trend (Fig. 16a)"][PAPER_SCALE].startswith("**reproduced** (paper, Psi 0% x ")
    assert rows["largest adhering diameter (Fig. 8)"][PAPER_SCALE] == "**not run**: no kept paper-scale run of the tapoff sweep"
    assert "<th>verdict at paper scale</th>" in html and "At paper scale (kept runs): " in md
    # the bottom line opens the report, before the detailed table, in colour
    assert md.index("## Bottom line") < md.index("## Comparison with the paper") < md.index("## Provenance")
    assert html.index("<h2>Bottom line</h2>") < html.index("<h2>Comparison with the paper</h2>")
    assert 'class="verdict v-reproduced"' in html and "v-not-run" in html


def test_report_command_rewrites_the_report(small_db, tmp_path):
    done = pipeline(["report", "--db", small_db / "study.db", "--study", "paper-smoke", "--runs", small_db / "runs",
                     "--out", tmp_path / "again"], cwd=REPO, check_rc=0)
    assert (tmp_path / "again" / "index.html").exists()
    assert "fake failure for the test" in (tmp_path / "again" / "report.md").read_text()


def test_compare_sets_the_two_solvers_side_by_side(fineflow, tmp_path):
    done = fake_study(fineflow, tmp_path, "tapoff", 2, extra_args=("--solver", "both", "--yade", FAKE_YADE), report=True,
                      FAKE_YADE_SHIFT="0.05")
    assert done.returncode == 0, done.stderr
    runs = load_runs(tmp_path / "study.db")
    assert sorted({r.solver for r in runs}) == ["core", "yade"]
    out = pipeline(["compare", "--db", tmp_path / "study.db", "--out", tmp_path / "compare"], cwd=REPO, check_rc=0).stdout
    metrics_table, throughput = out.split("## Throughput")
    lines = [l for l in metrics_table.splitlines() if l.startswith("| tap-off")]
    psi = [l for l in lines if "| psi | final |" in l]
    others = [l for l in lines if "| psi | final |" not in l]
    assert len(psi) == 3 and all("**no**" in l for l in psi), "YADE's psi is shifted by 0.05: a disagreement"
    assert len(others) == 3 * 14  # the fake's 15 metrics less psi
    assert all("| yes |" in l for l in others if "undefined in both solvers" not in l)
    assert sum("undefined in both solvers" in l for l in others) == 3, "lambda without fines: null in both"
    speed = [l for l in throughput.splitlines() if l.startswith("| tap-off")]
    assert len(speed) == 3 and all(l.rstrip(" |").endswith("| 1") for l in speed), "the fake's rates are equal"
    assert (tmp_path / "report" / "compare.md").exists(), "study --solver both writes the comparison beside the report"


def _repose_run(z0_nm, seed, angle_2h_d, angle_fit, retained):
    return Run(run_id=seed * 1000 + int(z0_nm * 10), case_id=f"r{z0_nm}-{seed}", case_type="repose", case_name="r",
               seed=seed, scale="smoke", fine_fraction=None, z0=z0_nm * 1e-9,
               canonical={"case_type": "repose", "powders": {"coarse": {"psd": {"name": "fines"}}}},
               sweep="repose_fines", solver="core", solver_version="x", code_version="v", commit="", dirty=False,
               build_type="", host="", threads=1, started="", ended="", wall_seconds=1.0, steps=1, particles=1,
               particle_steps_per_second=1.0, status="completed", error=None, run_dir="",
               metrics={("repose_angle_2h_d", "final"): (angle_2h_d, "deg", None),
                        ("repose_angle_fit", "final"): (angle_fit, "deg", None),
                        ("repose_retained_fraction", "final"): (retained, "1", None)})


def test_repose_row_judges_atan_2h_d_and_retention_and_reports_the_fit_beside():
    spread = ((1, -1.0), (2, 0.0), (3, 1.0))
    def runs(steep_at_low_z0):
        high, low = (47.0, 37.0) if steep_at_low_z0 else (37.0, 47.0)
        return ([_repose_run(0.5, s, high + d, 20.0 + 8 * d, 0.9 + 0.01 * d) for s, d in spread] +
                [_repose_run(1.0, s, low + d, 21.0 - 8 * d, 0.6 + 0.01 * d) for s, d in spread])
    row = {r.quantity: r for r in analysis.comparison_table(runs(True))}["repose fines, z0 0.5 vs 1.0 nm (Fig. 5)"]
    # the fit's difference is inside its noise, and the fit is not judged: reproduced on the other two
    assert row.verdict == analysis.REPRODUCED and row.agree is True
    assert "atan(2H/D)" in row.ours and "fit, not judged" in row.basis
    flipped = {r.quantity: r for r in analysis.comparison_table(runs(False))}["repose fines, z0 0.5 vs 1.0 nm (Fig. 5)"]
    assert flipped.verdict == analysis.NOT_REPRODUCED and flipped.agree is False


def test_a_repose_row_whose_powder_did_not_run_names_its_own_points():
    """The fines' repose ran, pda45's did not: the pda45 row lacks the pda45 points of
    repose_fines, not the sweep (whose fines points ran)."""
    fines = [_repose_run(z0, s, 40.0 + s, 20.0, 0.8) for z0 in (0.5, 1.0) for s in (1, 2)]
    rows = {r.quantity: r for r in analysis.comparison_table(fines)}
    assert rows["repose fines, z0 0.5 vs 1.0 nm (Fig. 5)"].verdict != analysis.NOT_RUN
    pda45 = rows["repose pda45, z0 0.5 vs 1.0 nm (Fig. 5)"]
    assert (pda45.verdict, pda45.basis) == (analysis.NOT_RUN, "no run of the pda45 points of the repose_fines sweep")
    assert pda45.from_yade.basis == "no kept YADE run of the pda45 points of the repose_fines sweep"
    # the baseline is the whole repose sweep: its row names the sweep
    assert rows["repose baseline, z0 0.5 vs 1.0 nm (Fig. 5)"].basis == "no run of the repose sweep"


def test_paper_scale_reference_runs_fill_their_column(tmp_path):
    from pipeline import paper_scale
    refs = paper_scale.load()
    psi0 = [r for r in refs if points.sweep_x(r) == 0.0]
    assert psi0 and psi0[0].value("psi", "final") > 0.4, "the committed Psi = 0 paper-scale run"
    shape = {0.0: 0.46, 1.0: 0.47, 2.0: 0.47}
    runs = [_run(p, s, v) for p, v in shape.items() for s in (1, 2, 3)]
    rows = {r.quantity: r for r in analysis.comparison_table(runs, refs)}
    psi_column = rows["psi (Fig. 13a)"].paper_scale
    # per Psi, the mean and 95% t-interval of the committed runs' values
    from pipeline.stats import estimate
    for psi in (0.0, 1.5, 3.8):
        e = estimate([r.value("psi", "final") for r in refs if points.sweep_x(r) == psi])
        assert f"Psi {psi:g}%: {e.mean:.4g} ± {e.half_width:.2g} (seeds 1, 2" in psi_column, psi_column
    assert " um (seeds 1, 2" in rows["Rbar_eq at Psi = 0 (Fig. 18b)"].paper_scale
    # grouped by Psi, seeds in the order given
    fake = paper_scale.load(_paper_scale_dir(tmp_path / "fake", [(psi, seed, {("psi", "final"): value}) for psi, seed, value
                                                                 in [(0.0, 1, 0.5), (3.8, 1, 0.25), (0.0, 2, 0.75), (1.5, 1, None)]]))
    # mean of 1 and 1.5, half-width t(0.975, 1) x 0.3536 / sqrt(2) = 12.706 x 0.25 = 3.18; one seed: its value
    assert paper_scale.column(fake, ("psi", "final"), 2.0, "x") == "Psi 0%: 1.25 ± 3.2 x (seeds 1, 2); Psi 3.8%: 0.5 x (seed 1)"
    # every row that reads psi shows its values; a difference of two metrics shows none
    assert rows["psi optimum (Fig. 13a)"].paper_scale == psi_column
    assert rows["psi change at Psi = 3.8% (Fig. 13a)"].paper_scale == psi_column
    assert rows["PI trend beyond a uniform pattern of the same N (Fig. 15)"].paper_scale == ""
    bad = tmp_path / "broken-run"
    bad.mkdir()
    for name in ("case.json", "run.json"):
        (bad / name).write_text("{}")
    (bad / "metrics.json").write_text("{not json")
    with pytest.raises(ValueError, match=r"broken-run/metrics.json: not valid JSON"):
        paper_scale.load(tmp_path)


# --------------------------------------------------------------------------------------------
# The verdict at paper scale: each row's rule applied to the paper-scale reference runs alone

T2, T1, T4 = 4.302652729911275, 12.706204736174698, 2.7764451051977987  # t(0.975, dof 2, 1, 4), from tables


def _paper_scale_dir(root, runs):
    """A paper-scale reference folder as data/reference/paper_scale/ holds: one folder per
    (Psi %, seed, {(metric, stage): value})."""
    import json
    for psi, seed, metrics in runs:
        folder = root / f"spreading-psi{psi:g}-s{seed}"
        folder.mkdir(parents=True)
        (folder / "case.json").write_text(json.dumps({"case_type": "spreading", "scale": "paper", "fine_fraction": psi / 100}))
        (folder / "run.json").write_text(json.dumps({"seed": seed, "code_version": "test", "status": "completed"}))
        (folder / "metrics.json").write_text(json.dumps(
            {"metrics": [{"name": n, "stage": s, "value": v} for (n, s), v in metrics.items()]}))
    return root


def _psi_dir(root, at_3p8):
    """psi at Psi = 0: 0.499, 0.500, 0.501 (three seeds); at 3.8%: the two values given."""
    return _paper_scale_dir(root, [(0.0, s, {("psi", "final"): v}) for s, v in ((1, 0.499), (2, 0.500), (3, 0.501))] +
                                  [(3.8, s, {("psi", "final"): v}) for s, v in zip((1, 2), at_3p8)])


def test_paper_scale_verdict_rests_on_the_paper_scale_runs_alone(tmp_path):
    from pipeline import paper_scale, report
    # Psi 0: mean 0.5, sd 0.001 (n 3); Psi 3.8%: mean 0.47, sd 0.001 sqrt 2 (n 2). Change -6%; its
    # interval (the row's rule): the Welch half-width of the difference over 0.5. Variances of
    # the means 1e-6/3 and 1e-6, Welch dof (4/3)^2 / ((1/3)^2/2 + 1) = 1.6842, t(0.975) there
    # 5.1762 (scipy's t quantile at a fractional dof), so 5.1762 sqrt(4/3) 1e-3 / 0.5 = 0.011954:
    # [-7.20%, -4.80%], below 0 and holding the paper's -5.56%
    dof = (4 / 3) ** 2 / ((1 / 3) ** 2 / 2 + 1)
    assert dof == pytest.approx(1.684211, abs=1e-6)
    from scipy import stats as st
    noise = st.t.ppf(0.975, dof) * math.sqrt(4 / 3) * 1e-3 / 0.5
    assert noise == pytest.approx(0.011954, abs=1e-6)
    refs = paper_scale.load(_psi_dir(tmp_path / "fall", (0.469, 0.471)))
    rows = {r.quantity: r for r in analysis.comparison_table([], refs)}
    change = rows["psi change at Psi = 3.8% (Fig. 13a)"]
    at = change.at_paper_scale
    assert at.verdict == analysis.REPRODUCED
    assert at.basis == f"change 95% interval [{-0.06 - noise:+.2%}, {-0.06 + noise:+.2%}] (Welch, the two points' seeds)"
    assert at.support == "paper, Psi 0% x 3 seeds, 3.8% x 2 seeds"
    assert change.verdict == analysis.NOT_RUN and change.ours == "not run", "no study runs: ours unchanged"
    cell = report.paper_scale_verdict(change)
    assert cell == (f"**reproduced** (paper, Psi 0% x 3 seeds, 3.8% x 2 seeds): change 95% interval [{-0.06 - noise:+.2%}, "
                    f"{-0.06 + noise:+.2%}] (Welch, the two points' seeds)")
    # the axis row: Psi 0's interval 0.5 +- 0.0025 inside 0.49-0.53, Psi 3.8%'s 0.47 +- 0.0127 wholly below
    axis = rows["psi (Fig. 13a)"].at_paper_scale
    assert axis.verdict == analysis.NOT_REPRODUCED
    assert axis.basis.startswith("per-point 95% CIs: 1 inside the axis, 1 wholly outside, 0 across an edge")
    # what two Psi values cannot judge: not run, with what is missing
    at_optimum = rows["psi change at the optimum (Fig. 13a)"].at_paper_scale
    assert (at_optimum.verdict, at_optimum.basis) == (analysis.NOT_RUN, "no completed run at Psi = 1.5%")
    optimum = rows["psi optimum (Fig. 13a)"].at_paper_scale
    assert (optimum.verdict, optimum.basis) == (analysis.NOT_RUN, "2 Psi values run in Psi 0-4%: an optimum needs 3")

    # a rise of 6% instead: the same spreads, so the same half-width: [+4.80%, +7.20%], the paper's
    # -5.56% outside it
    rise = {r.quantity: r for r in analysis.comparison_table([], paper_scale.load(_psi_dir(tmp_path / "rise", (0.529, 0.531))))}
    rise = rise["psi change at Psi = 3.8% (Fig. 13a)"].at_paper_scale
    assert rise.verdict == analysis.NOT_REPRODUCED
    assert rise.basis == f"change 95% interval [{0.06 - noise:+.2%}, {0.06 + noise:+.2%}] (Welch, the two points' seeds)"
    # a fall of 2% (0.489, 0.491): the paper's sign beyond the interval, but not its size: the
    # interval [-3.20%, -0.80%] excludes -5.56%, so not reproduced
    small = {r.quantity: r for r in analysis.comparison_table([], paper_scale.load(_psi_dir(tmp_path / "small", (0.489, 0.491))))}
    small = small["psi change at Psi = 3.8% (Fig. 13a)"].at_paper_scale
    assert small.verdict == analysis.NOT_REPRODUCED and "leans" not in small.note
    # one seed at 3.8%: no interval, so inconclusive
    single = {r.quantity: r for r in analysis.comparison_table([], paper_scale.load(_psi_dir(tmp_path / "one", (0.47,))))}
    single = single["psi change at Psi = 3.8% (Fig. 13a)"].at_paper_scale
    assert single.verdict == analysis.INCONCLUSIVE and single.basis == "one seed: no interval"
    assert single.support == "paper, Psi 0% x 3 seeds, 3.8% x 1 seed" and "leans towards the paper" in single.note


def test_the_same_rule_judges_the_study_and_the_paper_scale_runs(tmp_path):
    """Study runs with the paper-scale runs' values get the paper-scale runs' verdict and basis:
    one function judges both; only the support names other runs."""
    from pipeline import paper_scale
    refs = paper_scale.load(_psi_dir(tmp_path, (0.469, 0.471)))
    study = [_run(0.0, s, v) for s, v in ((1, 0.499), (2, 0.500), (3, 0.501))] + [_run(3.8, s, v) for s, v in ((1, 0.469), (2, 0.471))]
    rows = analysis.comparison_table(study, refs)
    judged = [r for r in rows if r.quantity.startswith("psi")]
    assert len(judged) == 4
    for r in judged:
        assert (r.verdict, r.basis, r.note) == (r.at_paper_scale.verdict, r.at_paper_scale.basis, r.at_paper_scale.note), r.quantity
    change = next(r for r in rows if r.quantity == "psi change at Psi = 3.8% (Fig. 13a)")
    assert change.support == "smoke, 2 points x 2-3 seeds" and change.at_paper_scale.support == "paper, Psi 0% x 3 seeds, 3.8% x 2 seeds"


def test_paper_scale_trend_needs_three_psi_values(tmp_path):
    from pipeline import paper_scale
    # gamma_f = 201 + 10 Psi +- 1 (two seeds a Psi): least squares gives slope 10 exactly; residuals
    # +-1, so s^2 = 6 / 4; Sxx = 2 (1.7667^2 + 0.2667^2 + 2.0333^2) = 14.653; the slope's 95%
    # half-width t4 sqrt(1.5 / 14.653) = 0.888: [9.11, 10.9], rising like the paper's
    xbar = (0 + 1.5 + 3.8) / 3
    sxx = 2 * sum((x - xbar) ** 2 for x in (0.0, 1.5, 3.8))
    hw = T4 * math.sqrt(1.5 / sxx)
    assert hw == pytest.approx(0.8883, abs=1e-4)
    runs = [(psi, s, {("gamma_f", "deposited"): 201 + 10 * psi + d, ("pi_uncorrected", "final"): 1.2 + 0.1 * psi + d / 100})
            for psi in (0.0, 1.5, 3.8) for s, d in ((1, -1.0), (2, 1.0))]
    rows = {r.quantity: r for r in analysis.comparison_table([], paper_scale.load(_paper_scale_dir(tmp_path, runs)))}
    trend = rows["gamma_f trend (Fig. 16a)"].at_paper_scale
    assert trend.verdict == analysis.REPRODUCED
    assert trend.basis == f"least-squares slope over 6 runs: 10 per %, 95% CI [{10 - hw:.3g}, {10 + hw:.3g}]"
    assert f"[{10 - hw:.3g}, {10 + hw:.3g}]" == "[9.11, 10.9]"
    assert trend.support == "paper, Psi 0% x 2 seeds, 1.5% x 2 seeds, 3.8% x 2 seeds"
    # (the kept runs are full spreading runs: their deposition stands for the force-ratio sweep's)
    # PI is judged in Psi 0.5-4% only: two Psi values there, too few for a slope: not run
    pi = rows["PI trend (Fig. 15)"].at_paper_scale
    assert (pi.verdict, pi.basis) == (analysis.NOT_RUN, "2 Psi values run in Psi 0.5-4%: a slope needs 3")
    # the point at the transition: no run at Psi = 4%
    assert rows["gamma_f at the transition (Fig. 16a)"].at_paper_scale.basis == "no completed run at Psi = 4%"


def test_rows_without_paper_scale_data_say_so(tmp_path):
    from pipeline import paper_scale, report
    refs = paper_scale.load(_psi_dir(tmp_path, (0.469, 0.471)))  # spreading runs with psi only
    rows = {r.quantity: r for r in analysis.comparison_table([], refs)}
    for name, runs_of in (("repose fines, z0 0.5 vs 1.0 nm (Fig. 5)", "the fines points of the repose_fines sweep"),
                          ("escape radius vs Eq. 12", "the escape sweep"),
                          ("largest adhering diameter (Fig. 8)", "the tapoff sweep")):
        at = rows[name].at_paper_scale
        assert (at.verdict, at.basis, at.support) == (analysis.NOT_RUN, f"no kept paper-scale run of {runs_of}", "")
        assert report.paper_scale_verdict(rows[name]) == f"**not run**: no kept paper-scale run of {runs_of}"
    # spreading runs that lack a metric ran, but give no value of it: inconclusive, not "not run"
    xi = rows["xi (Fig. 13b)"].at_paper_scale
    assert (xi.verdict, xi.basis) == (analysis.INCONCLUSIVE, "2 Psi values run, 0 with a value: the axis check needs 1")
    # no kept runs at all: every row says so, and the study's verdicts stand as before
    shape = {0.0: 0.46, 1.0: 0.47, 2.0: 0.47}
    study = [_run(p, s, v) for p, v in shape.items() for s in (1, 2, 3)]
    without, with_refs = analysis.comparison_table(study), analysis.comparison_table(study, refs)
    assert all(r.at_paper_scale.verdict == analysis.NOT_RUN for r in without)
    assert [(r.verdict, r.basis, r.support) for r in without] == [(r.verdict, r.basis, r.support) for r in with_refs]
    # the Markdown table and its HTML carry the columns, and the counts per set of runs
    lines = report.comparison_lines(with_refs)
    header = lines[0].split(" | ")
    assert header[header.index("verdict") + 4] == "verdict at paper scale"
    xi_line = next(l for l in lines if l.startswith("| xi (Fig. 13b) |")).split(" | ")
    assert xi_line[header.index("verdict at paper scale")].startswith("**inconclusive**")
    at_paper = [r.at_paper_scale.verdict for r in with_refs]
    assert f"At paper scale (kept runs): {report.counts(at_paper)}." in lines[-1]
    assert f"{at_paper.count(analysis.NOT_RUN)} **not run**" in lines[-1] and at_paper.count(analysis.NOT_RUN) > 10
    assert "<th>verdict at paper scale</th>" in report._markdown_to_html("\n".join(lines), "t")


def test_paper_scale_verdict_of_the_committed_runs():
    """psi at Psi = 3.8% against Psi = 0 from the committed metrics.json files, by hand: the
    Welch interval of the difference of the seed means over Psi = 0's mean, the row's rule."""
    import json
    from scipy import stats as st
    from pipeline import paper_scale
    values = {}
    for path in sorted((REPO / "data" / "reference" / "paper_scale").glob("*/metrics.json")):
        case = json.loads((path.parent / "case.json").read_text())
        psi = [m["value"] for m in json.loads(path.read_text())["metrics"] if (m["name"], m["stage"]) == ("psi", "final")]
        values.setdefault(round(100 * case["fine_fraction"], 6), []).extend(psi)

    def mean_var(xs):
        m = sum(xs) / len(xs)
        return m, sum((x - m) ** 2 for x in xs) / (len(xs) - 1) / len(xs), len(xs)

    (m0, v0, n0), (m38, v38, n38) = mean_var(values[0.0]), mean_var(values[3.8])
    dof = (v0 + v38) ** 2 / (v0 ** 2 / (n0 - 1) + v38 ** 2 / (n38 - 1))
    rel = (m38 - m0) / m0
    noise = st.t.ppf(0.975, dof) * math.sqrt(v0 + v38) / m0
    row = {r.quantity: r for r in analysis.comparison_table([], paper_scale.load())}["psi change at Psi = 3.8% (Fig. 13a)"].at_paper_scale
    assert row.basis == f"change 95% interval [{rel - noise:+.2%}, {rel + noise:+.2%}] (Welch, the two points' seeds)"
    expected = (analysis.NOT_REPRODUCED if abs(rel + 0.0556) > noise else
                analysis.REPRODUCED if abs(rel) > noise else analysis.INCONCLUSIVE)
    assert row.verdict == expected
    assert row.support == f"paper, Psi 0% x {len(values[0.0])} seeds, 3.8% x {len(values[3.8])} seeds"
