"""Spreading at smoke scale end to end: every stage is written, the blade
empties the pile, results are bit-identical for the same seed at 1 and 2 threads, and a run
killed part-way and resumed from its checkpoint ends bit-identical to an uninterrupted one."""
import json
import signal
import subprocess
import time

import pytest

from conftest import BINARY, read_snapshot, run, run_json

STAGES = ["inserted", "deposited"] + [f"blade_{k}" for k in range(1, 7)] + ["final"]


def test_every_stage_and_a_physical_bed(spreading_run):
    record = run_json(spreading_run)
    assert record["status"] == "completed"
    assert record["stages"] == STAGES
    assert record["end_reason"] == "no particle ahead of the blade"
    assert record["deposition"]["pile"]["settled"] is True
    case = json.loads((spreading_run / "case.json").read_text())
    header, rows = read_snapshot(spreading_run / "snapshots" / "final.csv")
    blade = next(w for w in header["walls"] if w["name"] == "blade")
    front = blade["center"][0] + blade["half_extents"][0]
    assert abs(front - record["blade_travel"]) < 1e-9
    gap = case["blade"]["gap"]
    for r in rows:
        # nothing below the bed, nothing left in the pile ahead of the blade
        assert r["z"] - r["radius"] > -0.05 * r["radius"]
        assert not (front < r["x"] < front + case["spreading"]["ahead_window"])
    # the layer the blade laid between the pile's place and its front is about one gap thick:
    # particles there sit below ~gap + d_max (the travel, hence the layer's length, varies)
    behind = [r for r in rows if case["geometry"]["pile_length"] < r["x"] < front]
    assert behind, "the blade laid a layer"
    assert max(r["z"] + r["radius"] for r in behind) < 2.5 * gap
    fines = sum(1 for r in rows if r["species"] == 1)
    assert fines == record["fine_particles"] > 0


def test_same_seed_same_bits_at_two_threads(spreading_case, spreading_run):
    tmp, case = spreading_case
    out = tmp / "two_threads"
    run(["run", str(case), "--out", str(out), "--threads", "2"])
    for stage in STAGES:
        assert (out / "snapshots" / f"{stage}.csv").read_bytes() == \
            (spreading_run / "snapshots" / f"{stage}.csv").read_bytes(), stage


def kill_at_checkpoint(case, out, wanted):
    """Starts a checkpointing run and kills it (SIGKILL) once its checkpoint's runner state
    satisfies `wanted`; returns the checkpoint file."""
    process = subprocess.Popen([BINARY, "run", str(case), "--out", str(out), "--threads", "1",
                                "--checkpoint-every-steps", "20000"],
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    checkpoint = out / "checkpoint.json"
    deadline = time.time() + 300
    while time.time() < deadline and process.poll() is None:
        if checkpoint.exists():
            try:
                if wanted(json.loads(checkpoint.read_text())["runner"]):
                    break
            except (json.JSONDecodeError, KeyError):
                pass  # being replaced right now
        time.sleep(0.1)
    process.send_signal(signal.SIGKILL)
    process.wait()
    return checkpoint


def test_killed_run_resumes_bit_identical(spreading_case, spreading_run):
    tmp, case = spreading_case
    out = tmp / "killed"
    # killed during the blade's travel: resumed mid-phase, not at a stage
    checkpoint = kill_at_checkpoint(case, out, lambda state: state.get("phase") == "spreading"
                                    and state.get("next_stage", 0) >= 3)
    assert run_json(out)["status"] == "running", "killed before it finished"
    run(["run", "--resume", str(out), "--threads", "1"])
    record = run_json(out)
    assert record["status"] == "completed"
    assert record["resumed_from_step"] > 0
    # the record is the whole run's: two segments, the first counted up to the checkpoint the
    # second resumed from
    segments = record["segments"]
    assert len(segments) == 2
    assert segments[0]["steps"] == segments[1]["first_step"] == record["resumed_from_step"]
    assert sum(s["steps"] for s in segments) == record["steps"]
    assert record["checkpoints_written"] == sum(s["checkpoints_written"] for s in segments)
    assert segments[0]["checkpoints_written"] >= 1
    assert record["compute_seconds"] == pytest.approx(sum(s["compute_seconds"] for s in segments))
    assert record["wall_seconds"] == pytest.approx(sum(s["wall_seconds"] for s in segments))
    assert record["particle_steps_per_second"] == pytest.approx(
        record["steps"] * record["particles"] / record["compute_seconds"])
    for stage in STAGES:
        assert (out / "snapshots" / f"{stage}.csv").read_bytes() == \
            (spreading_run / "snapshots" / f"{stage}.csv").read_bytes(), stage
    assert (out / "series.csv").read_text() == (spreading_run / "series.csv").read_text()
    assert not checkpoint.exists(), "a completed run removes its checkpoint"


def test_corrupt_or_foreign_checkpoint_is_refused(spreading_case, tmp_path):
    tmp, case = spreading_case
    out = tmp_path / "partial"
    checkpoint = kill_at_checkpoint(case, out, lambda state: True)
    before = (out / "run.json").read_bytes()
    good = checkpoint.read_text()

    checkpoint.write_text(good[: len(good) // 2])
    result = run(["run", "--resume", str(out)], check=False)
    assert result.returncode == 2 and "checkpoint.json" in result.stderr

    foreign = json.loads(good)
    foreign["case_id"] = "0123456789abcdef"
    checkpoint.write_text(json.dumps(foreign))
    result = run(["run", "--resume", str(out)], check=False)
    assert result.returncode == 2 and "belongs to case 0123456789abcdef" in result.stderr

    foreign = json.loads(good)
    foreign["version"] = 99
    checkpoint.write_text(json.dumps(foreign))
    result = run(["run", "--resume", str(out)], check=False)
    assert result.returncode == 2 and "version 99" in result.stderr
    assert (out / "run.json").read_bytes() == before, "a refused resume leaves the run record untouched"
