"""Sweep expansion (docs/study.md, "Sweeps") and case-id stability through `fineflow case`."""
import json
from collections import Counter

import pytest

from conftest import REPO, pipeline
from pipeline import sweeps
from pipeline.solvers import Fineflow


def test_paper_study_expands_every_sweep_of_study_md():
    cases = sweeps.paper_study("smoke", seeds=2)
    by_sweep = Counter(c.sweep for c in cases)
    assert by_sweep == {"spreading": 10 * 2, "force_ratios": 11 * 2, "repose": 3 * 2, "escape": 1, "tapoff": 3 * 2}
    spreading = sorted({c.value for c in cases if c.sweep == "spreading"})
    assert spreading == [0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 3.8, 4.0]
    assert sorted({c.value for c in cases if c.sweep == "force_ratios"}) == list(range(0, 21, 2))
    assert sorted({c.value for c in cases if c.sweep == "repose"}) == [0.5, 0.7, 1.0]
    assert sorted({c.value for c in cases if c.sweep == "tapoff"}) == ["pda", "pdb", "pdc"]
    assert len({c.label for c in cases}) == len(cases), "labels name the case files: they must be unique"
    for c in cases:
        d = c.document
        assert d["scale"] == "smoke"
        if c.sweep in ("spreading", "force_ratios"):
            assert d["fine_fraction"] == pytest.approx(c.value / 100.0, abs=1e-15)
            assert d.get("spreading", {}).get("stop_after_deposition", False) == (c.sweep == "force_ratios")
        if c.sweep == "repose":
            assert d["materials"]["steel"]["z0"] == f"{c.value:g} nm"
        if c.sweep in ("tapoff", "escape"):
            assert d["materials"]["steel"]["z0"] == "0.7 nm"
            assert d["mode"] == ("tapoff" if c.sweep == "tapoff" else "escape")
    assert {c.seed for c in cases if c.sweep == "spreading"} == {1, 2}
    assert [c.seed for c in cases if c.sweep == "escape"] == [1], "the escape test is deterministic: one seed"


def test_only_and_bad_arguments():
    assert {c.sweep for c in sweeps.paper_study("quick", 1, ["tapoff", "repose"])} == {"tapoff", "repose"}
    with pytest.raises(ValueError, match="--only"):
        sweeps.paper_study("quick", 1, ["spreding"])
    with pytest.raises(ValueError, match="--scale"):
        sweeps.paper_study("huge", 1)
    with pytest.raises(ValueError, match="--seeds"):
        sweeps.paper_study("quick", 0)


def _ids(fineflow, tmp_path, docs):
    ff = Fineflow(fineflow)
    out = []
    for i, doc in enumerate(docs):
        path = tmp_path / f"case{i}.json"
        path.write_text(json.dumps(doc))
        out.append(ff.case_info(path)["case_id"])
    return out


def test_case_ids_are_stable_and_follow_every_parameter(fineflow, tmp_path):
    cases = [c for c in sweeps.paper_study("smoke", seeds=2) if c.sweep != "repose"]
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    first = _ids(fineflow, tmp_path / "a", [c.document for c in cases])
    again = _ids(fineflow, tmp_path / "b", [c.document for c in sweeps.paper_study("smoke", seeds=2) if c.sweep != "repose"])
    assert first == again, "the same inputs must give the same case ids"
    assert len(set(first)) == len(first), "every case of the study must have its own id"
    assert all(len(i) == 16 and int(i, 16) >= 0 for i in first)


def test_changed_parameter_gives_new_id_and_equivalent_forms_do_not(fineflow, tmp_path):
    base = {"case_type": "spreading", "scale": "smoke", "seed": 1, "fine_fraction": 0.015}
    variants = [
        base,
        dict(reversed(list(base.items()))),                     # key order
        dict(base, materials={"steel": {"z0": "0.7 nm"}}),       # the default, spelled out
        dict(base, materials={"steel": {"z0": 7e-10}}),          # in SI
        dict(base, fine_fraction=0.02),                          # a changed parameter
        dict(base, seed=2),
        dict(base, materials={"steel": {"z0": "0.5 nm"}}),
        dict(base, spreading={"stop_after_deposition": True}),
    ]
    ids = _ids(fineflow, tmp_path, variants)
    assert ids[0] == ids[1] == ids[2] == ids[3]
    assert len(set(ids[3:])) == len(ids[3:]), "each changed parameter must give a new case id"


def test_dry_run_writes_case_files_and_reports_invalid_ones(fineflow, tmp_path):
    done = pipeline(["study", "paper", "--scale", "smoke", "--seeds", "1", "--only", "escape,tapoff", "--dry-run",
                     "--runs", tmp_path, "--fineflow", fineflow], cwd=REPO, check_rc=0)
    lines = done.stdout.splitlines()[1:-1]  # a header, one line per run, the total
    assert len(lines) == 4
    for line in lines:
        case_id, solver, label = line.split()[:3]
        assert solver == "core" and len(case_id) == 16
        assert json.loads((tmp_path / "cases" / f"{label}.json").read_text())["scale"] == "smoke"
    assert sweeps.sweep_of_canonical({"case_type": "adhesion", "mode": "tapoff"}) == "tapoff"
