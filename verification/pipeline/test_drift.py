"""Drift: an injected change is flagged, a change of realisation only (seed noise) is not.

The database is filled through the fake solver (fake_fineflow.py; the real `fineflow db
ingest`): three powders x 4 seeds per code version. The fake's psi has seed noise
sigma = 0.003; the injected change is +0.05 (17 sigma)."""
import json

import pytest

from conftest import REPO, fake_study, pipeline

SEEDS = 4


@pytest.fixture(scope="module")
def drift_db(fineflow, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("drift")
    assert fake_study(fineflow, tmp, "tapoff", SEEDS, "fake-v1").returncode == 0
    # v2: the same code effect, but every seed's realisation reshuffled (as a refactoring that
    # changes the floating-point order would do to a chaotic granular flow)
    assert fake_study(fineflow, tmp, "tapoff", SEEDS, "fake-v2", FAKE_NOISE_SALT="reshuffled").returncode == 0
    # v3: the v1 realisations, psi shifted by +0.05: a real change
    assert fake_study(fineflow, tmp, "tapoff", SEEDS, "fake-v3", FAKE_SHIFT="0.05").returncode == 0
    return tmp


def drift(tmp, base, head, *extra):
    return pipeline(["drift", "--db", tmp / "study.db", "--base", base, "--head", head, "--out", tmp / f"drift-{head}", *extra],
                    cwd=REPO)


def test_injected_change_is_flagged(drift_db):
    done = drift(drift_db, "fake-v1", "fake-v3")
    assert done.returncode == 1, done.stdout + done.stderr
    flagged = [l for l in done.stdout.splitlines() if l.strip().startswith("FLAGGED")]
    assert len(flagged) == 3 * SEEDS, "every seed of every point, for psi only"
    assert all("psi@final" in l for l in flagged)
    rows = (drift_db / "drift-fake-v3" / "drift.csv").read_text().splitlines()
    psi = [r for r in rows if ",psi,final," in r]
    assert len(psi) == 3 * SEEDS
    for r in psi:
        change = float(r.split(",")[9])
        assert change == pytest.approx(0.05, abs=1e-12)
    for suffix in ("png", "svg"):
        assert (drift_db / "drift-fake-v3" / f"drift_versions.{suffix}").stat().st_size > 1000


def test_seed_noise_is_not_flagged(drift_db):
    done = drift(drift_db, "fake-v1", "fake-v2")
    assert done.returncode == 0, done.stdout
    assert "0 flagged" in done.stdout
    md = (drift_db / "drift-fake-v2" / "drift.md").read_text()
    assert "within seed noise" in md, "the values did change; they must be recognised as noise"


def test_identical_versions_flag_nothing_and_tolerances_apply(drift_db, tmp_path):
    assert drift(drift_db, "fake-v1", "fake-v1").returncode == 0
    loose = json.loads((REPO / "pipeline" / "drift_tolerances.json").read_text())
    loose["metrics"]["psi"] = {"abs": 0.1, "rel": 0.0}
    path = tmp_path / "loose.json"
    path.write_text(json.dumps(loose))
    assert drift(drift_db, "fake-v1", "fake-v3", "--tolerances", path).returncode == 0, "0.05 is within abs 0.1"


def test_unknown_revision_and_bad_tolerances_are_refused(drift_db, tmp_path):
    done = drift(drift_db, "fake-v1", "no-such-version")
    assert done.returncode == 2 and "no code version" in done.stderr and "fake-v2" in done.stderr
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"default": {"abs": -1, "rel": 0}, "noise_confidence": 0.99}))
    done = drift(drift_db, "fake-v1", "fake-v3", "--tolerances", bad)
    assert done.returncode == 2 and "default.abs" in done.stderr


# --- drift against a stored reference (data/reference/smoke/, docs/pipeline.md) -------------
def _reference(drift_db, version="fake-v1", *extra):
    out = drift_db / f"reference-{version}"
    done = pipeline(["drift-reference", "--db", drift_db / "study.db", "--code-version", version, "--out", out,
                     "--why", "test", *extra], cwd=REPO)
    return done, out


def _gate(drift_db, ref_dir, version, *extra):
    return pipeline(["drift", "--reference", ref_dir, "--db", drift_db / "study.db", "--code-version", version,
                     "--out", drift_db / f"gate-{version}", *extra], cwd=REPO)


def test_reference_holds_every_seed_with_its_provenance(drift_db):
    done, ref_dir = _reference(drift_db)
    assert done.returncode == 0, done.stderr
    doc = json.loads((ref_dir / "reference.json").read_text())
    assert doc["format"] == "fineflow-drift-reference" and doc["code_version"] == "fake-v1" and doc["why"] == "test"
    assert len(doc["points"]) == 3 and all(p["seeds"] == [1, 2, 3, 4] for p in doc["points"])
    psi = doc["points"][0]["metrics"]["psi@final"]
    assert len(psi["values"]) == SEEDS and psi["unit"] == "1"


def test_reference_gate_passes_a_reshuffled_realisation_and_flags_a_real_change(drift_db):
    _, ref_dir = _reference(drift_db)
    same = _gate(drift_db, ref_dir, "fake-v1")
    assert same.returncode == 0, same.stdout + same.stderr
    noise = _gate(drift_db, ref_dir, "fake-v2")
    assert noise.returncode == 0, "every seed's realisation changed, within the seed spread: " + noise.stdout
    shifted = _gate(drift_db, ref_dir, "fake-v3")
    assert shifted.returncode == 1, shifted.stdout
    flagged = [l for l in shifted.stdout.splitlines() if l.strip().startswith("FLAGGED")]
    assert len(flagged) == 1 and "psi@final" in flagged[0] and "systematic shift" in flagged[0], flagged
    assert (drift_db / "gate-fake-v3" / "drift_reference.md").exists()


def test_reference_needs_three_seeds_and_a_valid_file(drift_db, tmp_path):
    done, _ = _reference(drift_db, "fake-v1", "--min-seeds", "5")
    assert done.returncode == 2 and "fewer than 5 seeds" in done.stderr
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "reference.json").write_text(json.dumps({"format": "fineflow-drift-reference", "version": 1,
                                                     "code_version": "x", "points": [{"point": "p", "seeds": [1, 2],
                                                                                      "metrics": {"psi@final": {"values": [0.5]}}}]}))
    done = _gate(drift_db, bad, "fake-v1")
    assert done.returncode == 2 and "psi@final" in done.stderr and "one per seed" in done.stderr
    done = pipeline(["drift", "--reference", bad, "--base", "fake-v1", "--db", drift_db / "study.db"], cwd=REPO)
    assert done.returncode == 2 and "without --base" in done.stderr


def test_rare_outcomes_are_judged_against_the_reference_s_own_runs():
    from pipeline.reference import outcome_tail
    # one of 11 runs off a value all 33 reference runs share: 11/44 for exchangeable runs (chance)
    assert abs(outcome_tail(0, 33, 1, 11) - 11 / 44) < 1e-12
    # every run off it, as a changed set-up gives: C(11,11)/C(44,11)
    assert outcome_tail(0, 33, 11, 11) < 1e-9
    # defined in 2 of 30 reference runs and in none of 10 new ones: C(30,2)/C(40,2) = 435/780
    assert abs(outcome_tail(2, 30, 0, 10, at_least=False) - 435 / 780) < 1e-12
    # defined in all 30 and in none of 10: a metric gone
    assert abs(outcome_tail(30, 30, 0, 10, at_least=False) - 1 / 847660528) < 1e-15  # 1/C(40,10)


def test_gate_judges_a_metric_the_runs_never_define_against_the_reference_s_runs(drift_db):
    """The missing rule inside the gate: a metric the reference defines in 1 of its 12 runs and
    these 12 runs never define is within chance (C(12,1)/C(24,1) = 0.5), a warning; one the
    reference defines in all 12 is gone (1/C(24,12) = 3.7e-7, below the Bonferroni level)."""
    from pipeline import reference
    _, ref_dir = _reference(drift_db)
    doc = json.loads((ref_dir / "reference.json").read_text())
    assert sum(len(p["seeds"]) for p in doc["points"]) == 12
    for k, p in enumerate(doc["points"]):
        p["metrics"]["rare@final"] = {"values": [0.3 if k == 0 and s == 0 else None for s in range(SEEDS)], "unit": "1"}
        p["metrics"]["always@final"] = {"values": [0.3] * SEEDS, "unit": "1"}
    rows, warnings = reference.gate(doc, drift_db / "study.db", {}, code_version="fake-v2")
    flagged = [r for r in rows if r.flagged]
    assert [r.metric for r in flagged] == ["always@final"] and flagged[0].reason.startswith("missing"), flagged
    rare = [w for w in warnings if "rare@final" in w]
    assert len(rare) == 1 and "in 1 of 12 runs" in rare[0] and "(p = 0.5 " in rare[0], warnings
    assert "rare@final" not in {r.metric for r in rows}
