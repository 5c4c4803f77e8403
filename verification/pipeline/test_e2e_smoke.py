"""The real study end to end: the real `fineflow run`, `fineflow metrics` and `fineflow db
ingest`, then the report: every sweep of the smoke study with one seed, two cases at a time
(28 cases, 2.5 min on the 2-core VM, measured 2026-12-13). FINEFLOW_E2E_ESCAPE_ONLY=1 runs
only the escape sweep (one real case, seconds).

It needs the case runners of the cases-and-metrics issue. Until the merged tree's `fineflow
run` solves a spreading case (writes its snapshots) and has `fineflow metrics`, it is skipped
and says why."""
import json
import os
import subprocess

import pytest

from conftest import REPO, pipeline


def _capability(fineflow, tmp_path, full: bool) -> str | None:
    """None when the binary can run the study; otherwise the reason it cannot. The spreading
    probe (a smoke deposition, minutes here) only for the full study."""
    # `fineflow metrics --help` would print the main help and exit 0 even without the
    # subcommand, so look for it in the list of subcommands
    commands = subprocess.run([str(fineflow), "--help"], capture_output=True, text=True).stdout
    if not any(line.split()[:1] == ["metrics"] for line in commands.split("Subcommands:")[-1].splitlines()):
        return "`fineflow metrics` does not exist in this tree"
    if not full:
        return None
    case = tmp_path / "probe.json"
    case.write_text(json.dumps({"case_type": "spreading", "scale": "smoke", "seed": 1,
                                "spreading": {"stop_after_deposition": True}}))
    out = tmp_path / "probe"
    done = subprocess.run([str(fineflow), "run", str(case), "--out", str(out), "--threads", "2"], capture_output=True,
                          text=True, timeout=600)
    if done.returncode != 0:
        return f"`fineflow run` cannot run a smoke spreading case: {done.stderr.strip()[-300:]}"
    if not (out / "snapshots" / "deposited.csv").exists():
        return "`fineflow run` completes a spreading case without solving it (no deposited snapshot): the case runners are not in this tree"
    return None


def test_smoke_study_end_to_end(fineflow, tmp_path):
    full = os.environ.get("FINEFLOW_E2E_ESCAPE_ONLY") != "1"
    reason = _capability(fineflow, tmp_path, full)
    if reason:
        pytest.skip(reason)
    only = [] if full else ["--only", "escape"]
    workers = ["--workers", "2", "--threads", "1"] if full else ["--workers", "1", "--threads", "2"]
    done = pipeline(["study", "paper", "--scale", "smoke", "--seeds", "1", *workers, *only,
                     "--fineflow", fineflow, "--db", tmp_path / "smoke.db", "--runs", tmp_path / "runs",
                     "--report", tmp_path / "report", "--progress-seconds", "30"], cwd=REPO, timeout=1800)
    state = json.loads((tmp_path / "runs" / "studies" / "paper-smoke.json").read_text())
    failed = [(j["label"], j["error"]) for j in state["jobs"] if j["status"] == "failed"]
    assert not failed, failed
    assert done.returncode == 0, done.stderr[-2000:]
    md = (tmp_path / "report" / "report.md").read_text()
    rows = [l for l in md.split("## Comparison with the paper")[1].split("## Figures")[0].splitlines() if l.startswith("| ")]
    with_data = [r for r in rows[2:] if "no data" not in r]
    if full:
        assert len(with_data) >= len(rows[2:]) // 2, "most comparison rows must have our values"
    escape = [r for r in rows if r.startswith("| escape radius vs Eq. 12 |")]
    assert escape and "| yes |" in escape[0], f"the simulated escape radius must be within 2% of Eq. 12: {escape}"
    assert "## Cost of each case" in md and "| escape test |" in md
