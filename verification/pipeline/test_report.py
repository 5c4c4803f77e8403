"""Report generation from a small database (filled through the fake solver, fake_fineflow.py),
and the seed statistics and comparison logic it rests on."""
import math
import re

import pytest

from conftest import FAKE_YADE, REPO, fake_study, pipeline
from pipeline import analysis, stats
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
    assert change.ours == "no data", "no run at 3.8%: said, not interpolated"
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
    rows = {l.split(" | ")[0][2:]: l.split(" | ") for l in table}
    header = next(l.split(" | ") for l in table if l.startswith("| quantity | ours"))
    AGREE = header.index("agree")
    assert rows["psi (Fig. 13a)"][header.index("paper scale (our reference runs)")].startswith("Psi 0%: 0.477")
    # the fake's psi is 0.505 + 0.004 Psi%: inside the paper's axis, rising (no optimum at 1.5%)
    assert rows["psi (Fig. 13a)"][AGREE] == "yes"
    # its seed noise (0.003) is near the step between neighbouring points (0.002), so the
    # maximum lies somewhere in the upper half of the sweep, never near the paper's 1.5%
    assert rows["psi optimum (Fig. 13a)"][AGREE] == "no"
    assert float(re.search(r"maximum at Psi = ([0-9.]+)%", rows["psi optimum (Fig. 13a)"][1]).group(1)) >= 2.5
    assert rows["PI trend (Fig. 15)"][AGREE] == "yes", "the fake's PI rises by 0.15 per % against a noise of 0.02"
    assert rows["Rbar_eq trend (Fig. 18b)"][AGREE] == "yes"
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
    assert len(others) == 3 * 13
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


def test_paper_scale_reference_runs_fill_their_column(tmp_path):
    from pipeline import paper_scale
    refs = paper_scale.load()
    psi0 = [r for r in refs if r.fine_fraction_percent == 0.0]
    assert psi0 and psi0[0].metrics[("psi", "final")] > 0.4, "the committed Psi = 0 paper-scale run"
    shape = {0.0: 0.46, 1.0: 0.47, 2.0: 0.47}
    runs = [_run(p, s, v) for p, v in shape.items() for s in (1, 2, 3)]
    rows = {r.quantity: r for r in analysis.comparison_table(runs, refs)}
    psi_column = rows["psi (Fig. 13a)"].paper_scale
    assert psi_column.startswith("Psi 0%: 0.4774, 0.4803") and "(seeds 1, 2" in psi_column, psi_column
    assert "Psi 1.5%: 0.4887" in psi_column and "Psi 3.8%: 0.4766" in psi_column, psi_column
    assert "um (seeds 1, 2" in rows["Rbar_eq at Psi = 0 (Fig. 18b)"].paper_scale
    # grouped by Psi, seeds in the order given
    fake = [paper_scale.PaperScaleRun(f"r{k}", psi, seed, "v", {("psi", "final"): value})
            for k, (psi, seed, value) in enumerate([(0.0, 1, 0.5), (3.8, 1, 0.25), (0.0, 2, 0.75), (1.5, 1, None)])]
    assert paper_scale.column(fake, ("psi", "final"), 2.0, "x") == "Psi 0%: 1, 1.5 x (seeds 1, 2); Psi 3.8%: 0.5 x (seed 1)"
    assert rows["psi optimum (Fig. 13a)"].paper_scale == ""  # a row without one metric value stays empty
    bad = tmp_path / "broken-run"
    bad.mkdir()
    for name in ("case.json", "run.json"):
        (bad / name).write_text("{}")
    (bad / "metrics.json").write_text("{not json")
    with pytest.raises(ValueError, match=r"broken-run/metrics.json: not valid JSON"):
        paper_scale.load(tmp_path)
