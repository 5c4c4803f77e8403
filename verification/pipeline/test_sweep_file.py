"""A user's sweep table (`study FILE.json`, pipeline/sweep_file.py): named points, each a set of
case keys over a base case, checked with errors naming the file and JSON path, run by the same
pipeline into the same database, with case ids that differ from the unchanged case's."""
import json

import pytest

from conftest import FAKE, REPO, fake_env, fake_study, pipeline, state
from pipeline import db as results
from pipeline import overrides, sweep_file
from pipeline.sweeps import sweep_of_canonical

ESCAPE = {"case_type": "adhesion", "mode": "escape", "materials": {"steel": {"z0": "0.7 nm"}}}


def _write(tmp_path, doc, name="mine.json"):
    path = tmp_path / name
    path.write_text(json.dumps(doc))
    return path


def _sweep(**extra):
    doc = {"name": "z0-scan", "base": dict(ESCAPE),
           "points": [{"name": "reference"}, {"name": "z0-1nm", "set": {"materials.steel.z0": "1.0 nm"}},
                      {"name": "z0-1nm-mu0p3", "set": {"materials.steel.z0": "1.0 nm", "materials.steel.friction": 0.3}}]}
    doc.update(extra)
    return doc


def test_the_points_become_cases_over_the_base(tmp_path):
    (tmp_path / "base.json").write_text(json.dumps(dict(ESCAPE, name="my escape", seed=7)))
    sweep = sweep_file.read(_write(tmp_path, _sweep(base="base.json")))  # a case file beside the sweep file
    specs = sweep_file.cases(sweep, "smoke", 2)
    assert [s.label for s in specs] == ["z0-scan-reference-smoke-s1", "z0-scan-reference-smoke-s2",
                                        "z0-scan-z0-1nm-smoke-s1", "z0-scan-z0-1nm-smoke-s2",
                                        "z0-scan-z0-1nm-mu0p3-smoke-s1", "z0-scan-z0-1nm-mu0p3-smoke-s2"]
    last = specs[-1].document
    assert last["materials"]["steel"] == {"z0": "1.0 nm", "friction": 0.3} and last["mode"] == "escape"
    assert last["seed"] == 2 and last["scale"] == "smoke" and last["name"] == "sweep z0-scan z0-1nm-mu0p3"
    assert specs[0].document["materials"]["steel"] == {"z0": "0.7 nm"}, "a point without keys is the base"
    assert sweep_of_canonical(last) == "z0-scan", "never taken for a point of the paper's sweeps"
    assert sweep_file.study_name(sweep, specs) == "z0-scan-smoke"
    # no --scale: the base's own (none here), so no scale key is written
    plain = sweep_file.cases(sweep, None, 1, only=["z0-1nm"])
    assert [s.label for s in plain] == ["z0-scan-z0-1nm-s1"] and "scale" not in plain[0].document
    with pytest.raises(sweep_file.SweepFileError, match="--only: is 'nope', allowed the sweep's points: reference"):
        sweep_file.cases(sweep, None, 1, only=["nope"])


def test_a_grid_gives_every_combination_of_its_values(tmp_path):
    grid = {"materials.steel.z0": ["0.5 nm", "1.0 nm"], "materials.steel.friction": [0.2, 0.5, True]}
    sweep = sweep_file.read(_write(tmp_path, _sweep(points=[{"name": "base"}], grid=grid)))
    names = [p["name"] for p in sweep["points"]]
    assert names == ["base", "z0-0p5nm_friction-0p2", "z0-0p5nm_friction-0p5", "z0-0p5nm_friction-true",
                     "z0-1p0nm_friction-0p2", "z0-1p0nm_friction-0p5", "z0-1p0nm_friction-true"]
    assert sweep["points"][-2]["set"] == {"materials.steel.z0": "1.0 nm", "materials.steel.friction": 0.5}
    alone = sweep_file.read(_write(tmp_path, {"name": "g", "base": ESCAPE, "grid": {"blade.speed": ["10 mm/s"]}}))
    assert [p["name"] for p in alone["points"]] == ["speed-10mms"], "a grid needs no listed points"
    specs = sweep_file.cases(sweep, "smoke", 1, only=["z0-1p0nm_friction-0p5"])
    assert [s.document["materials"]["steel"] for s in specs] == [{"z0": "1.0 nm", "friction": 0.5}]


@pytest.mark.parametrize("change, says", [
    ({"grid": []}, r"\$.grid: an object of case keys"),
    ({"grid": {"blade.speed": []}}, r"\$.grid.blade.speed: a non-empty list"),
    ({"grid": {"seed": [1, 2]}}, r"\$.grid.seed: seed is set by --seeds"),
    ({"points": [{"name": "speed-10mms"}], "grid": {"blade.speed": ["10 mm/s"]}},
     r"\$.grid: the grid point blade.speed=10 mm/s would be named 'speed-10mms', which names another point too"),
    ({"extra": 1}, r"\$.extra: unknown key \(allowed: name, about, seeds, scale, scales, base, points, grid\)"),
    ({"builtin": {"label": "x-{scale}"}}, r"\$.builtin: only the built-in sweeps \(pipeline/sweep_files/\) have it"),
    ({"seeds": 0}, r"\$.seeds: is 0, allowed a whole number >= 1"),
    ({"scale": "huge"}, r"\$.scale: is 'huge', allowed smoke, quick, paper"),
    ({"scales": ["quick", "huge"]}, r"\$.scales: is \['quick', 'huge'\], allowed a list of the scales"),
    ({"about": 3}, r"\$.about: text"),
    ({"points": [{"name": "a", "set": {"blade.speed": {"per_scale": {"big": "1 mm/s"}}}}]},
     r"\$.points\[0\].set.blade.speed: a value per scale is \{\"per_scale\": \{SCALE: VALUE, ...\}\}"),
    ({"base": None}, r"\$.base: required"),
    ({"base": "missing.json"}, r"\$.base: cannot read the case file"),
    ({"points": []}, r"\$.points: required"),
    ({"name": "paper-z0"}, r"\$.name: 'paper-z0' is, or begins with, the name of a built-in study"),
    ({"name": "spreading"}, r"\$.name: 'spreading' is, or begins with, the name of a built-in"),
    ({"name": "a b"}, r"\$.name: is 'a b', allowed a name of letters"),
    ({"points": [{"name": "a"}, {"name": "a"}]}, r"\$.points\[1\].name: 'a' names an earlier point too"),
    ({"points": [{"name": "a", "sett": {}}]}, r"\$.points\[0\].sett: unknown key \(allowed: name, set\)"),
    ({"points": [{"set": {}}]}, r"\$.points\[0\].name: is None"),
    ({"points": [{"name": "a", "set": {"seed": 2}}]}, r"\$.points\[0\].set.seed: seed is set by --seeds"),
    ({"points": [{"name": "a", "set": {"materials.steel": {}, "materials.steel.z0": 1}}]},
     r"\$.points\[0\].set.materials.steel.z0: lies inside materials.steel"),
])
def test_a_bad_sweep_file_is_refused_naming_the_path(tmp_path, change, says):
    with pytest.raises(sweep_file.SweepFileError, match=says) as e:
        sweep_file.read(_write(tmp_path, _sweep(**change)))
    assert str(e.value).startswith(str(tmp_path / "mine.json") + ": ")


def test_values_per_scale_fixed_seeds_fixed_scale_and_the_scales_a_sweep_runs_at(tmp_path):
    speed = {"per_scale": {"smoke": "10 mm/s", "quick": "20 mm/s"}}
    sweep = sweep_file.read(_write(tmp_path, _sweep(points=[{"name": "a", "set": {"blade.speed": speed}}], seeds=1)))
    assert [(s.label, s.document["blade"]["speed"]) for s in sweep_file.cases(sweep, "quick", 3)] == \
        [("z0-scan-a-quick-s1", "20 mm/s")], "the quick value, one seed whatever --seeds"
    with pytest.raises(sweep_file.SweepFileError, match=r"\$.points\[0\].set.blade.speed: no value for the scale "
                                                        r"paper \(given for smoke, quick\)"):
        sweep_file.cases(sweep, "paper", 1)
    with pytest.raises(sweep_file.SweepFileError, match=r"\$.points\[0\].set.blade.speed: a value per scale needs"):
        sweep_file.cases(sweep, None, 1)
    fixed = sweep_file.read(_write(tmp_path, _sweep(scale="smoke", scales=["smoke"])))
    assert {s.document["scale"] for s in sweep_file.cases(fixed, "paper", 1)} == {"smoke"}, "its scale, whatever --scale"
    limited = sweep_file.read(_write(tmp_path, _sweep(scales=["quick", "paper"])))
    assert len(sweep_file.cases(limited, "paper", 1)) == 3
    with pytest.raises(sweep_file.SweepFileError, match=r"\$.scales: the sweep z0-scan runs at --scale quick or paper "
                                                        r"only, not smoke"):
        sweep_file.cases(limited, "smoke", 1)


def _builtin_names():
    return [p.stem for p in sorted(sweep_file.BUILTIN_DIR.glob("*.json"))]


def test_every_builtin_sweep_is_a_file_of_a_study():
    from pipeline import sweeps
    in_studies = [n for study in sweeps.STUDIES for n in (*sweeps.STUDY_SWEEPS[study], *sweeps.STUDY_OPTIONAL_SWEEPS[study])]
    # the main study runs some of the paper study's sweeps (at fewer points): each file once
    assert sorted(set(in_studies)) == _builtin_names(), "one sweep file per sweep of the studies, none left over"
    assert tuple(sweeps.STUDIES) == sweep_file.STUDY_NAMES, "a user's sweep may take no study's name"
    for name in _builtin_names():
        assert sweep_file.builtin(name)["name"] == name


@pytest.mark.parametrize("name", _builtin_names())
def test_a_builtin_sweep_copied_as_a_users_sweep_file_expands_to_the_same_cases(tmp_path, name):
    """What docs/pipeline.md tells a user to do: copy pipeline/sweep_files/NAME.json, give it a
    name of one's own and delete `builtin`. Its cases are the study's cases of that sweep but for
    their names (and labels): the same keys over the same base at every scale, the same seeds."""
    from pipeline import sweeps
    doc = json.loads((sweep_file.BUILTIN_DIR / f"{name}.json").read_text())
    del doc["builtin"]
    doc["name"] = f"my-{name}"
    mine = sweep_file.read(_write(tmp_path, doc))
    study = next(s for s in sweeps.STUDIES if name in (*sweeps.STUDY_SWEEPS[s], *sweeps.STUDY_OPTIONAL_SWEEPS[s]))
    scales = doc.get("scales", sweep_file.SCALES)
    for scale in scales:
        for seeds in (1, 2):
            theirs = [c for c in sweeps.STUDIES[study](scale, seeds, [name]) if c.value != "default"]  # less the reference
            ours = sweep_file.cases(mine, scale, seeds)
            assert len(ours) == len(theirs) > 0
            for a, b in zip(ours, theirs):
                point = a.value
                assert a.document["name"] == f"sweep my-{name} {point}"
                assert {k: v for k, v in a.document.items() if k != "name"} == \
                       {k: v for k, v in b.document.items() if k != "name"}, (scale, a.label, b.label)
                assert a.seed == b.seed and a.sweep == f"my-{name}" and sweep_of_canonical(a.document) == f"my-{name}"


def test_a_sweep_file_runs_into_the_database_with_its_own_case_ids(fineflow, tmp_path):
    unchanged = fake_study(fineflow, tmp_path, "escape", 1)  # the paper study's escape case: the base's physics
    assert unchanged.returncode == 0, unchanged.stderr
    path = _write(tmp_path, _sweep())
    common = ["--scale", "smoke", "--seeds", "1", "--fineflow", FAKE, "--db", tmp_path / "study.db",
              "--runs", tmp_path / "runs", "--report", tmp_path / "report", "--code-version", "fake-v1",
              "--progress-seconds", "0.5", "--threads", "1", "--workers", "2"]
    done = pipeline(["study", path, *common], cwd=REPO, env=fake_env(fineflow, tmp_path))
    assert done.returncode == 0, done.stderr
    jobs = {j["label"]: j for j in state(tmp_path, "z0-scan-smoke")["jobs"]}
    assert set(jobs) == {"z0-scan-reference-smoke-s1", "z0-scan-z0-1nm-smoke-s1", "z0-scan-z0-1nm-mu0p3-smoke-s1"}
    ids = {j["case_id"] for j in jobs.values()}
    assert len(ids) == 3 and state(tmp_path)["jobs"][0]["case_id"] not in ids, \
        "each point has its own case id, none the unchanged escape case's"
    runs = results.load_runs(tmp_path / "study.db", study="z0-scan-smoke")
    assert {r.case_id for r in runs} == ids and {r.sweep for r in runs} == {"z0-scan"}
    report = (tmp_path / "report" / "report.md").read_text()
    table = report.split("## Points", 1)[1]
    assert "| metric@stage | `reference` | `z0-1nm` | `z0-1nm-mu0p3` |" in table
    assert "## Bottom line" not in report, "a user's sweep is not compared with the paper"
    # --set on top of a sweep file: a key its points vary is refused, another enters every point
    varied = pipeline(["study", path, *common, "--set", "materials.steel.z0=2 nm", "--dry-run"], cwd=REPO,
                      env=fake_env(fineflow, tmp_path))
    assert varied.returncode == 2 and "the sweep z0-scan varies materials.steel.z0" in varied.stderr, varied.stderr
    shaped = pipeline(["study", path, *common, "--set", "materials.steel.restitution=0.5", "--dry-run"], cwd=REPO,
                      env=fake_env(fineflow, tmp_path), check_rc=0)
    assert "z0-scan-reference-smoke-s1-" + overrides.tag({"materials.steel.restitution": 0.5}) in shaped.stdout


def test_a_point_fineflow_refuses_is_named_by_its_path_in_the_file(fineflow, tmp_path):
    bad = _sweep(points=[{"name": "ok"}, {"name": "far", "set": {"materials.steel.z0": "1.0 parsec"}}])
    path = _write(tmp_path, bad)
    done = pipeline(["study", path, "--seeds", "1", "--fineflow", FAKE, "--runs", tmp_path / "runs",
                     "--db", tmp_path / "study.db", "--dry-run"], cwd=REPO, env=fake_env(fineflow, tmp_path))
    assert done.returncode == 2, done.stderr
    assert (f"{path}: $.points[1].set.materials.steel.z0: refused by fineflow case for the point 'far': "
            "$.materials.steel.z0: unit 'parsec'") in done.stderr, done.stderr
    base_bad = _write(tmp_path, _sweep(base=dict(ESCAPE, blade=3)), "base_bad.json")
    done = pipeline(["study", base_bad, "--seeds", "1", "--fineflow", FAKE, "--runs", tmp_path / "runs",
                     "--db", tmp_path / "study.db", "--dry-run"], cwd=REPO, env=fake_env(fineflow, tmp_path))
    assert done.returncode == 2 and f"{base_bad}: $.base: refused by fineflow case" in done.stderr, done.stderr
    assert "$.blade: unknown key" in done.stderr
    grid_bad = _write(tmp_path, _sweep(points=[], grid={"materials.steel.z0": ["1 nm", "2 parsec"]}), "grid_bad.json")
    done = pipeline(["study", grid_bad, "--seeds", "1", "--fineflow", FAKE, "--runs", tmp_path / "runs",
                     "--db", tmp_path / "study.db", "--dry-run"], cwd=REPO, env=fake_env(fineflow, tmp_path))
    assert done.returncode == 2, done.stderr
    assert (f"{grid_bad}: $.grid.materials.steel.z0: refused by fineflow case for the point 'z0-2parsec': "
            "$.materials.steel.z0: unit 'parsec'") in done.stderr, done.stderr


def test_the_example_sweep_file_reads_and_its_cases_are_valid(fineflow, tmp_path):
    path = REPO / "examples" / "sweeps" / "escape_z0.json"
    sweep = sweep_file.read(path)
    assert len(sweep["points"]) == 4
    done = pipeline(["study", path, "--scale", "smoke", "--seeds", "1", "--fineflow", fineflow,
                     "--runs", tmp_path / "runs", "--db", tmp_path / "study.db", "--dry-run"], cwd=REPO, check_rc=0)
    assert len([l for l in done.stdout.splitlines() if " escape-z0-" in l]) == len(sweep["points"]), done.stdout
