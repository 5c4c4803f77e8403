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
    assert by_sweep == {"spreading": 10 * 2, "force_ratios": 11 * 2, "repose": 3 * 2, "repose_fines": 2 * 3 * 2, "escape": 1, "tapoff": 3 * 2}
    spreading = sorted({c.value for c in cases if c.sweep == "spreading"})
    assert spreading == [0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 3.8, 4.0]
    assert sorted({c.value for c in cases if c.sweep == "force_ratios"}) == list(range(0, 21, 2))
    assert sorted({c.value for c in cases if c.sweep == "repose"}) == [0.5, 0.7, 1.0]
    assert sorted({c.value for c in cases if c.sweep == "repose_fines"}) == [0.5, 0.7, 1.0]
    assert sorted({c.value for c in cases if c.sweep == "tapoff"}) == ["pda", "pdb", "pdc"]
    assert len({c.label for c in cases}) == len(cases), "labels name the case files: they must be unique"
    for c in cases:
        d = c.document
        assert d["scale"] == "smoke"
        if c.sweep in ("spreading", "force_ratios"):
            assert d["fine_fraction"] == pytest.approx(c.value / 100.0, abs=1e-15)
            assert d.get("spreading", {}).get("stop_after_deposition", False) == (c.sweep == "force_ratios")
        if c.sweep in ("repose", "repose_fines"):
            assert d["materials"]["steel"]["z0"] == f"{c.value:g} nm"
            powder = d.get("powders", {}).get("coarse", {}).get("psd", "baseline")
            assert powder in ("baseline", "fines", "pda45")
            # a fine powder's heap: the baseline's count in a cylinder scaled by d50
            assert ("cylinder" in d) == (powder != "baseline") == (c.sweep == "repose_fines")
        if c.sweep in ("tapoff", "escape"):
            assert d["materials"]["steel"]["z0"] == "0.7 nm"
            assert d["mode"] == ("tapoff" if c.sweep == "tapoff" else "escape")
    repose = Counter(c.document.get("powders", {}).get("coarse", {}).get("psd", "baseline")
                     for c in cases if c.sweep.startswith("repose"))
    assert repose == {"baseline": 6, "fines": 6, "pda45": 6}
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
    cases = [c for c in sweeps.paper_study("smoke", seeds=2) if not c.sweep.startswith("repose")]
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    first = _ids(fineflow, tmp_path / "a", [c.document for c in cases])
    again = _ids(fineflow, tmp_path / "b", [c.document for c in sweeps.paper_study("smoke", seeds=2) if not c.sweep.startswith("repose")])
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


def test_variant_sweeps_are_optional_and_share_the_unchanged_case():
    assert not {c.sweep for c in sweeps.paper_study("quick", 1)} & set(sweeps.VARIANT_SWEEPS), \
        "the variant sweeps run only when --only names them"
    cases = sweeps.paper_study("quick", 3, ["spreading", "sensitivity", "process_window"])
    labels = [c.label for c in cases]
    assert len(labels) == len(set(labels)), "the unchanged case is listed once, whichever sweeps share it"
    reference = [c for c in cases if c.label.startswith("spreading-psi0-quick-")]
    assert sorted(c.seed for c in reference) == [1, 2, 3, 4], "the unchanged case keeps at least 4 seeds"
    by_variant = Counter(c.value for c in cases if c.sweep in ("sensitivity", "process_window"))
    assert all(n == 3 for v, n in by_variant.items() if v != "default")
    assert len(by_variant) - 1 == len(sweeps.VARIANT_SWEEPS["sensitivity"]) + len(sweeps.VARIANT_SWEEPS["process_window"])
    gap4 = next(c.document for c in cases if c.label == "process_window-gap-4d50-quick-s1")
    # the pile keeps its height over the gap: quick's 0.80 x 4/3
    assert gap4["blade"]["gap"] == "356 um" and gap4["geometry"]["pile_volume_factor"] == pytest.approx(0.80 * 4 / 3)
    tall = next(c.document for c in sweeps.paper_study("paper", 1, ["open_choices"]) if "pile-1p5" in c.label)
    assert tall["geometry"]["pile_volume_factor"] == pytest.approx(0.60)
    with pytest.raises(ValueError, match="process_window"):
        sweeps.paper_study("smoke", 1, ["process_window"])
    with pytest.raises(ValueError, match="parameter_pairs"):
        sweeps.paper_study("smoke", 1, ["parameter_pairs"])


def test_a_pair_sets_both_of_its_changes():
    pairs = {c.value: c.document for c in sweeps.paper_study("quick", 1, ["parameter_pairs"]) if c.value != "default"}
    assert pairs["friction-0p2-rolling-0p1"]["materials"] == {"steel": {"friction": 0.2, "rolling_friction": 0.1}}
    assert pairs["no-vdw-rolling-0p1"]["model"] == {"adhesion": "none"}
    assert pairs["no-vdw-rolling-0p1"]["materials"] == {"steel": {"rolling_friction": 0.1}}
    gap = pairs["gap-4d50-no-vdw"]
    assert gap["model"] == {"adhesion": "none"} and gap["blade"]["gap"] == "356 um"
    assert gap["geometry"]["pile_volume_factor"] == pytest.approx(0.80 * 4 / 3)


def test_variant_cases_are_valid_with_their_own_ids_and_sweeps(fineflow, tmp_path):
    cases = sweeps.paper_study("smoke", 1, ["sensitivity", "open_choices"])
    cases += [c for c in sweeps.paper_study("quick", 1, ["parameter_pairs"]) if c.value != "default"]
    ff = Fineflow(fineflow)
    ids = {}
    for c in cases:
        path = tmp_path / f"{c.label}.json"
        path.write_text(json.dumps(c.document))
        info = ff.case_info(path)
        ids[c.label] = info["case_id"]
        canon = info["canonical"]
        if c.value == "default":
            assert sweeps.sweep_of_canonical(canon) == "spreading" and sweeps.variant_of_canonical(canon) is None
        else:
            assert sweeps.sweep_of_canonical(canon) == c.sweep, "a variant is never a point of the paper's sweeps"
            assert sweeps.variant_of_canonical(canon) == (c.sweep, c.value)
    assert len(set(ids.values())) == len(ids), "every variant has its own case id"


def test_the_variant_sweeps_set_case_keys_as_a_sweep_file_does():
    """Each variant is a named point of dotted case keys (pipeline/overrides.py), the shape of a
    sweep file's points: a key the study owns, or a nested object, would not be."""
    from pipeline import overrides
    for sweep, variants in sweeps.VARIANT_SWEEPS.items():
        for variant, _what, keys in variants:
            for key, value in keys.items():
                overrides.check_key(key, f"{sweep} {variant} {key}")
                # a value per scale (the pile factor) is the one object a point's value may be
                assert not isinstance(value, dict) or list(value) == ["per_scale"], \
                    f"{sweep} {variant} {key}: a nested object, not a dotted key"
    doc = next(c.document for c in sweeps.variant_cases("open_choices", "quick", 1) if "blade-friction-0p70" in c.label)
    assert doc["materials"] == {"bladewall": {"friction": 1.05}} and doc["blade"] == {"material": "bladewall"}
