# A YADE run killed after its first checkpoint and resumed (`run_case.py --resume OUT_DIR`)
# records exactly what an uninterrupted run records: every snapshot and series.csv byte for
# byte, and the same metrics.json values. Also what the YADE runner refuses outright.
import json
import os
import subprocess
import time

from crosscode import RunFolder, run_yade, write_case, yade_command, yade_env

CASE = {"case_type": "spreading", "scale": "smoke", "seed": 3, "model": {"profile": "yade_viscel"},
        "output": {"vtk": False}, "deposition": {"max_time": "4 ms"},
        "spreading": {"stages": 2, "stage_spacing": "50 um", "max_travel": "150 um"}}


def files(run_dir):
    names = ["series.csv"] + [os.path.join("snapshots", n) for n in sorted(os.listdir(os.path.join(run_dir, "snapshots")))]
    return {n: open(os.path.join(run_dir, n), "rb").read() for n in names}


def test_killed_run_resumes_bit_identically(tmp_path):
    f = str(write_case(tmp_path / "spreading.json", CASE))
    whole = run_yade(f, str(tmp_path / "whole"))
    assert not os.path.exists(tmp_path / "whole" / "checkpoint.json"), "a completed run keeps no checkpoint"

    cut = str(tmp_path / "cut")
    started = time.monotonic()
    p = subprocess.Popen(yade_command(f, cut, "--checkpoint-interval", "1e-9"), env=yade_env(),
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    checkpoint = os.path.join(cut, "checkpoint.json")
    deadline = time.monotonic() + 600
    while not os.path.exists(checkpoint) and p.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    assert os.path.exists(checkpoint), "no checkpoint was written: " + (p.stderr.read() if p.poll() is not None else "")
    until_checkpoint = time.monotonic() - started
    p.kill()
    p.wait()
    killed = json.load(open(os.path.join(cut, "run.json")))
    assert killed["status"] == "running", "the run was killed before it completed"
    step = json.load(open(checkpoint))["step"]
    before = json.load(open(checkpoint))["record"]["wall_seconds_before_resume"]
    assert 0 < before <= until_checkpoint, "the checkpoint keeps the wall time its segment ran"
    print("killed after the checkpoint at step %d of %d; stages written: %s"
          % (step, whole.run["steps"], killed.get("stages")))

    r = subprocess.run(yade_command("--resume", cut), env=yade_env(), capture_output=True, text=True, timeout=900)
    resumed = RunFolder(cut)
    assert resumed.run["status"] == "completed", "resume failed: %s\n%s" % (resumed.run.get("error"), r.stderr[-3000:])
    assert resumed.run["resumed"][0]["step"] == step
    assert resumed.run["wall_seconds"] > before, "the wall time counts every segment, not the last one's"
    assert resumed.run["steps"] == whole.run["steps"] and resumed.stages() == whole.stages()
    a, b = files(whole.path), files(cut)
    assert sorted(a) == sorted(b)
    for name in a:
        assert a[name] == b[name], name + " differs between the uninterrupted and the resumed run"
    (doc_a, values_a), (doc_b, values_b) = whole.metrics(), resumed.metrics()
    assert values_a == values_b and doc_a["metrics"] == doc_b["metrics"] and doc_a["series"] == doc_b["series"]
    assert not os.path.exists(checkpoint)


def test_resume_of_a_folder_without_run_record_is_refused(tmp_path):
    r = subprocess.run(yade_command("--resume", str(tmp_path / "nothing")), env=yade_env(), capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 2
    assert "not a run folder" in r.stderr


def test_rounded_blade_is_refused_with_the_wall_named(tmp_path):
    # YADE's boxes have square edges: a case with a rounded blade fails at once, naming the key
    case = dict(CASE, blade={"edge_radius": "20 um"})
    f = str(write_case(tmp_path / "rounded.json", case))
    r = subprocess.run(yade_command(f, str(tmp_path / "out")), env=yade_env(), capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 2
    assert "edge_radius" in r.stderr and "\"blade\"" in r.stderr and "square edges only" in r.stderr, r.stderr[-2000:]
