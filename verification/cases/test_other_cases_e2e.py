"""Repose and adhesion at smoke scale end to end: every stage is written and the
results are physical; the escape test's critical radius agrees with Eq. 12."""
import json
import math

from conftest import read_snapshot, run, run_json, write_case


def test_repose_heap(tmp_path):
    case = write_case(tmp_path, "repose", {"case_type": "repose", "scale": "smoke", "seed": 2,
                                           "output": {"vtk": False}})
    out = tmp_path / "run"
    run(["run", str(case), "--out", str(out), "--threads", "1"])
    record = run_json(out)
    assert record["status"] == "completed"
    assert record["stages"] == ["inserted", "filled", "lifted", "final"]
    _, filled = read_snapshot(out / "snapshots" / "filled.csv")
    header, heap = read_snapshot(out / "snapshots" / "final.csv")
    canonical = json.loads((out / "case.json").read_text())
    radius = canonical["cylinder"]["radius"]
    assert all(math.hypot(r["x"], r["y"]) < radius + 1e-9 for r in filled), "filled inside the cylinder"
    # the heap spreads beyond the cylinder and is lower than the column was
    assert max(math.hypot(r["x"], r["y"]) for r in heap) > radius
    assert max(r["z"] for r in heap) < max(r["z"] for r in filled)
    assert not next(w for w in header["walls"] if w["name"] == "cylinder")["active"]


def test_escape_critical_radius_matches_eq12(tmp_path):
    case = write_case(tmp_path, "escape", {"case_type": "adhesion", "mode": "escape", "output": {"vtk": False}})
    out = tmp_path / "run"
    run(["run", str(case), "--out", str(out), "--threads", "1"])
    record = run_json(out)
    assert record["stages"] == ["round_0", "round_1", "round_2", "final"]
    lo, hi = record["escape"]["bracket"]
    analytic = record["escape"]["critical_radius_eq12"]
    assert analytic == __import__("pytest").approx(10.037e-6, rel=1e-3)
    # the bracket is narrow and within 2% of Eq. 12 (docs/study.md, Case 3, (a))
    assert hi - lo < 0.01 * analytic
    assert abs(0.5 * (lo + hi) - analytic) < 0.02 * analytic
    for k, round_ in enumerate(record["escape"]["rounds"]):
        outcomes = [r["outcome"] for r in round_]
        assert "undecided" not in outcomes, f"round {k}"
        # monotone: all adhered radii below all escaped ones
        radii = [r["radius"] for r in round_]
        assert radii == sorted(radii)
        assert outcomes == sorted(outcomes)  # "adhered" < "escaped"


def test_tapoff_break_near_20_um(tmp_path):
    case = write_case(tmp_path, "tapoff", {"case_type": "adhesion", "mode": "tapoff", "scale": "smoke",
                                           "seed": 5, "output": {"vtk": False}})
    out = tmp_path / "run"
    run(["run", str(case), "--out", str(out), "--threads", "1"])
    record = run_json(out)
    assert record["stages"] == ["settled", "final"]
    header, rows = read_snapshot(out / "snapshots" / "final.csv")
    plate = next(w for w in header["walls"] if w["name"] == "bed")["point"][2]
    assert plate < -1e-5, "the plate moved away"
    adhered = [2 * r["radius"] for r in rows if r["z"] - r["radius"] - plate <= r["radius"] / 4]
    free = [2 * r["radius"] for r in rows if r["z"] - r["radius"] - plate > r["radius"] / 4]
    assert adhered and free
    # at V_tap = 7 mm/s the kinetic energy of a ~20 um particle equals its well depth
    # (docs/study.md, Case 3, (b)): a sharp break, small ones stay, large ones leave
    assert 15e-6 < max(adhered) < 25e-6
    assert max(adhered) < min(free) * 1.05
