#!/usr/bin/python3
"""A fake `fineflow` for testing the pipeline's orchestration without the heavy solver.

This is a test double, not a stub of the product: `case` and `db` are passed to the real
binary (FAKE_REAL_FINEFLOW), so case ids and database rows are the real ones; only `run` and
`metrics` are faked, writing a run folder as docs/formats.md describes (run.json, case.json,
snapshots/final.csv, metrics.json) in milliseconds; `run --resume DIR` continues a run from the
checkpoint.json a fake run left (FAKE_CHECKPOINT_AT), refusing one of another code version or
case as the real solvers do (exit 2, the folder untouched). Metric values are synthetic: a smooth
function of the swept parameter plus seed noise, so figures, drift and comparison have
something to measure.

Environment:
  FAKE_REAL_FINEFLOW   the real fineflow binary (required)
  FAKE_CODE_VERSION    code_version written into run.json and metrics.json (required)
  FAKE_LOG             append one line "run <case file stem>" per run (optional)
  FAKE_FAIL            comma-separated case file stems whose run fails (optional)
  FAKE_SLEEP           seconds each run takes (default 0)
  FAKE_SHIFT           added to every psi value (drift: an injected change), read at `run`
  FAKE_NOISE_SALT      changes every seed's noise (drift: a change of realisation only)
  FAKE_SOLVER          "core" (default) or "yade": the solver named in run.json
  FAKE_FAIL_METRICS    when set, `metrics` fails
  FAKE_CHECKPOINT_AT   a run writes checkpoint.json (the core's or YADE's format, by FAKE_SOLVER)
                       after this step of its 10, removed when it completes
  FAKE_REFUSE_RESUME   comma-separated case file stems whose `run --resume` refuses the checkpoint
"""
import hashlib
import json
import math
import os
import socket
import subprocess
import sys
import time
from pathlib import Path


def real(argv):
    os.execv(os.environ["FAKE_REAL_FINEFLOW"], [os.environ["FAKE_REAL_FINEFLOW"]] + argv)


def now():
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())


def noise(case_id: str, name: str) -> float:
    """A deterministic standard-normal-ish number per (case, metric, salt)."""
    salt = os.environ.get("FAKE_NOISE_SALT", "")
    h = hashlib.sha256(f"{case_id}/{name}/{salt}".encode()).digest()
    u1 = (int.from_bytes(h[:8], "big") + 1) / 2.0**64
    u2 = int.from_bytes(h[8:16], "big") / 2.0**64
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


def write_json(path: Path, data):
    path.write_text(json.dumps(data, indent=2) + "\n")


STEPS = 10


def case_info(case_file) -> dict:
    return json.loads(subprocess.run([os.environ["FAKE_REAL_FINEFLOW"], "case", str(case_file)], check=True,
                                     capture_output=True, text=True).stdout)


def log(line: str):
    if os.environ.get("FAKE_LOG"):
        with open(os.environ["FAKE_LOG"], "a") as f:
            f.write(line + "\n")


def write_checkpoint(out: Path, record: dict, step: int):
    if record["solver"] == "yade":
        doc = {"format": "fineflow-yade-checkpoint", "version": 1, "case_id": record["case_id"],
               "code_version": record["code_version"], "step": step, "record": record}
    else:
        doc = {"format": "fineflow-checkpoint", "version": 1, "case_id": record["case_id"], "code_commit": record["commit"],
               "record": record, "engine": {"steps": step}}
    write_json(out / "checkpoint.json", doc)


def run(case_file: str, out: str, threads: str):
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    info = case_info(case_file)
    stem = Path(case_file).stem
    log(f"run {stem}")
    record = {"solver": os.environ.get("FAKE_SOLVER", "core"), "solver_version": "fake-1",
              "code_version": os.environ["FAKE_CODE_VERSION"], "commit": "0" * 40, "dirty": False,
              "build_type": "Release", "compiler": "fake", "host": socket.gethostname(), "threads": int(threads),
              "threads_requested": int(threads),
              "case_file": case_file, "case_id": info["case_id"], "case_type": info["canonical"]["case_type"],
              "seed": info["canonical"].get("seed", 1), "start": now(), "status": "running", "error": None,
              "fake_shift": float(os.environ.get("FAKE_SHIFT", "0"))}
    write_json(out / "run.json", record)
    write_json(out / "case.json", info["canonical"])
    steps_from(out, record, stem, 0)


def resume(out: str):
    """`run --resume DIR`: as the real solvers, refuses a checkpoint of another code version or
    case with exit 2 and leaves the folder as it is."""
    out = Path(out)
    record = json.loads((out / "run.json").read_text())
    cp = json.loads((out / "checkpoint.json").read_text())
    version = cp["code_version"] if cp["format"] == "fineflow-yade-checkpoint" else cp["record"]["code_version"]
    step = cp["step"] if cp["format"] == "fineflow-yade-checkpoint" else cp["engine"]["steps"]
    case_id = case_info(out / "case.json")["case_id"]
    stem = Path(record["case_file"]).stem
    log(f"resume {stem} {step}")
    refused = stem in os.environ.get("FAKE_REFUSE_RESUME", "").split(",")
    if refused or version != os.environ["FAKE_CODE_VERSION"] or cp["case_id"] != case_id:
        print(f"fineflow run: error: {out}/checkpoint.json: of code {version}, case {cp['case_id']}: refused",
              file=sys.stderr)
        sys.exit(2)
    record = dict(cp["record"], resumed_from_step=step)
    write_json(out / "run.json", record)
    steps_from(out, record, stem, step)


def steps_from(out: Path, record: dict, stem: str, first: int):
    """Steps first+1..STEPS of a run, then its outcome."""
    sleep = float(os.environ.get("FAKE_SLEEP", "0"))
    checkpoint_at = int(os.environ.get("FAKE_CHECKPOINT_AT", "0"))
    steps = STEPS
    for k in range(first + 1, steps + 1):
        time.sleep(sleep / steps)
        print(f"[fake] step {k}/{steps} ({100.0 * k / steps:.1f}%) t=0 s  ETA 0 s  1e6 particle-steps/s", file=sys.stderr,
              flush=True)
        if k == checkpoint_at:
            write_checkpoint(out, record, k)
    if stem in os.environ.get("FAKE_FAIL", "").split(","):
        record.update(status="failed", error="fake failure for the test", end=now(), wall_seconds=sleep)
        write_json(out / "run.json", record)
        print("fineflow run: error: fake failure for the test", file=sys.stderr)
        sys.exit(2)
    snapshots = out / "snapshots"
    snapshots.mkdir(exist_ok=True)
    header = {"format": "fineflow-snapshot", "version": 1, "solver": record["solver"], "stage": "final", "time": 0.0,
              "step": steps, "box": {"lo": [0, 0, 0], "hi": [1e-3, 3e-4, 1e-3], "periodic": [False, True, False]},
              "walls": [], "species": ["coarse", "fine"]}
    rows = [f"{i},{i % 2},{2e-5 + 1e-6 * (i % 5):.17g},1e-12,{1e-5 * i:.17g},{1e-4:.17g},{3e-5 * (i % 4) + 2e-5:.17g},0,0,0,0,0,0"
            for i in range(40)]
    (snapshots / "final.csv").write_text("# fineflow-snapshot " + json.dumps(header) + "\n"
                                         "id,species,radius,mass,x,y,z,vx,vy,vz,wx,wy,wz\n" + "\n".join(rows) + "\n")
    (out / "checkpoint.json").unlink(missing_ok=True)
    record.update(status="completed", end=now(), wall_seconds=sleep + 0.01, steps=steps, simulated_time=1e-3,
                  compute_seconds=sleep, particles=40, dt=1e-7, particle_steps_per_second=4e5 * (1 + 0.01 * noise(record["case_id"], "rate")),
                  stages=["final"])
    write_json(out / "run.json", record)


def metrics(run_dir: str):
    if os.environ.get("FAKE_FAIL_METRICS"):
        sys.exit("fineflow metrics: error: fake metrics failure for the test")
    run_dir = Path(run_dir)
    case = json.loads((run_dir / "case.json").read_text())
    record = json.loads((run_dir / "run.json").read_text())
    cid = record["case_id"]
    psi_pct = 100.0 * case.get("fine_fraction", 0.0)
    shift = record.get("fake_shift", 0.0)  # set at run time, so a yade run keeps its own
    values = [("psi", "final", 0.505 + 0.004 * psi_pct + 0.003 * noise(cid, "psi") + shift, "1"),
              ("xi", "final", 0.18 - 0.004 * psi_pct + 0.005 * noise(cid, "xi"), "1"),
              ("alpha_range", "final", 5.8 + 0.05 * psi_pct + 0.05 * noise(cid, "alpha"), "1"),
              ("alpha_overlap", "final", 3.8 + 0.05 * psi_pct + 0.05 * noise(cid, "alpha_overlap"), "1"),
              ("pi_uncorrected", "final", 1.1 + 0.15 * psi_pct + 0.02 * noise(cid, "pi"), "1"),
              ("pi_uncorrected_uniform", "final", 1.08 + 0.05 * psi_pct + 0.01 * noise(cid, "pi_u"), "1"),
              ("pi", "final", 1.0 + 0.1 * psi_pct + 0.02 * noise(cid, "pi_c"), "1"),
              ("gamma_f", "deposited", 200 + 15 * psi_pct + 5 * noise(cid, "gf"), "1"),
              ("gamma_e", "deposited", 5e-4 + 3e-5 * psi_pct + 1e-5 * noise(cid, "ge"), "1"),
              ("req_pairs_mean", "deposited", 18.5e-6 - 1e-6 * psi_pct + 2e-7 * noise(cid, "rbar"), "m"),
              ("req_mean", "deposited", 19.0e-6 - 1e-6 * psi_pct + 2e-7 * noise(cid, "rbar_bed"), "m"),
              ("lambda", "deposited", None if psi_pct == 0 else 50.0 / psi_pct, "1"),
              ("repose_angle_fit", "final", 30 + 10 * noise(cid, "angle") * 0.1, "deg"),
              ("repose_angle_2h_d", "final", 32 + noise(cid, "angle_2h_d"), "deg"),
              ("repose_retained_fraction", "final", 0.5 + 0.05 * noise(cid, "retained"), "1")]
    doc = {"format": "fineflow-metrics", "version": 1, "case_id": cid, "case_type": case["case_type"],
           "solver": record["solver"], "code_version": os.environ["FAKE_CODE_VERSION"],
           "metrics": [dict(name=n, stage=s, value=v, unit=u, **({"note": "no fines"} if v is None else {}))
                       for n, s, v, u in values],
           "series": [{"name": "req_histogram", "stage": "deposited", "x_unit": "m", "unit": "1",
                       "x": [10e-6, 20e-6, 30e-6], "value": [0.2, 0.5, 0.3]}]}
    write_json(run_dir / "metrics.json", doc)


def main():
    argv = sys.argv[1:]
    if not argv:
        sys.exit("fake fineflow: a subcommand is required")
    if argv[0] in ("case", "db"):
        real(argv)
    if argv[:2] == ["run", "--resume"]:
        resume(argv[2])
    elif argv[0] == "run":
        run(argv[1], argv[argv.index("--out") + 1], argv[argv.index("--threads") + 1])
    elif argv[0] == "metrics":
        metrics(argv[1])
    else:
        sys.exit(f"fake fineflow: unknown subcommand {argv[0]}")


if __name__ == "__main__":
    main()
