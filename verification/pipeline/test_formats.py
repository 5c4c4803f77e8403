"""fineflow_formats against files `fineflow case` writes (the exported world and contact
coefficients of the escape example) and against files that are not what they should be."""
import json
import subprocess

import pytest

from conftest import REPO
from fineflow_formats import coefficients, run_folder, snapshots, world


@pytest.fixture(scope="module")
def export(fineflow, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("export")
    done = subprocess.run([str(fineflow), "case", str(REPO / "examples" / "cases" / "escape.json"), "--initial-world",
                           str(tmp / "world.csv"), "--contact-coefficients", str(tmp / "coefficients.csv")],
                          capture_output=True, text=True, check=True)
    return tmp, json.loads(done.stdout)


def test_the_exported_world_and_coefficients(export):
    tmp, info = export
    w = world.read_initial_world(info)
    n = len(w["particles"])
    assert n == 12 and all(p["radius"] > 0 for p in w["particles"]) and len(w["box"]["lo"]) == 3
    pairs, walls = coefficients.read_contact_coefficients(tmp / "coefficients.csv")
    assert len(pairs) == n * (n - 1) // 2 and all(i < j for i, j in pairs)
    assert all(c["kn"] > 0 for c in pairs.values()) and walls
    with pytest.raises(coefficients.CoefficientsError, match=r"world.csv: line 1 does not start with"):
        coefficients.read_contact_coefficients(tmp / "world.csv")


def test_a_snapshot_round_trips(export, tmp_path):
    tmp, _ = export
    snap = snapshots.read_snapshot(tmp / "world.csv")
    rows = list(zip(*(snap.data[c].tolist() for c in snapshots.COLUMNS)))
    snapshots.write_snapshot(tmp_path / "copy.csv", snap.header, rows)
    again = snapshots.read_snapshot(tmp_path / "copy.csv")
    assert again.header == snap.header
    assert all((again.data[c] == snap.data[c]).all() for c in snapshots.COLUMNS), "doubles written exactly"


def test_run_folder_json(tmp_path):
    run_folder.write_json(tmp_path / "deep" / "run.json", {"b": 1, "a": [1.5]})
    assert (tmp_path / "deep" / "run.json").read_text() == '{\n  "a": [\n    1.5\n  ],\n  "b": 1\n}\n'
    assert run_folder.read_run(tmp_path / "deep") == {"a": [1.5], "b": 1}
    assert run_folder.read_metrics(tmp_path, required=False) is None
    with pytest.raises(run_folder.RunFolderError, match=r"metrics.json: cannot read the kept run: No such file"):
        run_folder.read_metrics(tmp_path, what="the kept run")
    (tmp_path / "run.json").write_text("{not json")
    assert run_folder.read_run(tmp_path, required=False) is None
    with pytest.raises(run_folder.RunFolderError, match=r"run.json: not valid JSON"):
        run_folder.read_run(tmp_path)
    values = run_folder.metric_values({"metrics": [{"name": "psi", "stage": "final", "value": 0.5}]}, "m.json")
    assert values == {("psi", "final"): (0.5, "", None)}
    with pytest.raises(run_folder.RunFolderError, match=r"m.json: \$.metrics must list objects"):
        run_folder.metric_values({"metrics": [{"name": "psi"}]}, "m.json")
