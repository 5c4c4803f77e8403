# Helpers of the cross-code tests: run one case file through `fineflow run` and through
# yade_cases/run_case.py, and read both run folders back (interchange format v1).
import json, math, os, subprocess

import numpy as np

SOURCE = os.environ.get("FINEFLOW_SOURCE_DIR", os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
BINARY = os.environ.get("FINEFLOW_BINARY", os.path.join(SOURCE, "build", "release", "fineflow"))
RUN_CASE = os.path.join(SOURCE, "yade_cases", "run_case.py")

RHO, E_C, G = 5500.0, 10e6, 9.81


def mass(r, rho=RHO):
    return 4.0 / 3.0 * math.pi * r ** 3 * rho


def write_case(path, case):
    with open(path, "w") as f:
        json.dump(case, f, indent=1)
    return path


def run_core(case_file, out_dir):
    p = subprocess.run([BINARY, "run", case_file, "--out", out_dir, "--threads", "1"],
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, "fineflow run failed: " + p.stderr[-2000:]
    return RunFolder(out_dir)


def run_yade(case_file, out_dir):
    env = dict(os.environ, FINEFLOW_BINARY=BINARY, OMP_NUM_THREADS="1")
    p = subprocess.run(["yade", "-n", "-j", "1", "-x", RUN_CASE, case_file, out_dir], capture_output=True,
                       text=True, timeout=900, env=env)
    run = json.load(open(os.path.join(out_dir, "run.json")))
    assert run["status"] == "completed", "run_case.py failed: %s\n%s" % (run.get("error"), p.stderr[-3000:])
    return RunFolder(out_dir)


class RunFolder:
    def __init__(self, path):
        self.path = path
        self.run = json.load(open(os.path.join(path, "run.json")))

    def snapshot(self, stage):
        with open(os.path.join(self.path, "snapshots", stage + ".csv")) as f:
            header = json.loads(f.readline()[len("# fineflow-snapshot "):])
            columns = f.readline().strip().split(",")
            data = np.loadtxt(f, delimiter=",", ndmin=2)
        assert header["format"] == "fineflow-snapshot" and header["version"] == 1
        return header, {c: data[:, k] for k, c in enumerate(columns)}

    def stages(self):
        return self.run["stages"]

    def history(self):
        """time -> {column: array} over every stage, in order."""
        out = []
        for s in self.stages():
            h, d = self.snapshot(s)
            out.append((h["time"], d))
        return out


def same_dt(core, yade):
    assert core.run["dt"] == yade.run["dt"], "both codes must run the same dt"


def per_seed(tmp_path, name, case_of_seed, seeds, measure):
    """Runs case_of_seed(seed) in both codes (same dt) for every seed and collects
    measure(code, run) -> {quantity: value} as {code: {quantity: [value per seed]}}."""
    m = {"core": {}, "yade": {}}
    for seed in seeds:
        f = str(write_case(tmp_path / ("%s%d.json" % (name, seed)), case_of_seed(seed)))
        runs = {"core": run_core(f, str(tmp_path / ("%s_core%d" % (name, seed)))),
                "yade": run_yade(f, str(tmp_path / ("%s_yade%d" % (name, seed))))}
        same_dt(runs["core"], runs["yade"])
        for code, run in runs.items():
            for quantity, value in measure(code, run).items():
                m[code].setdefault(quantity, []).append(value)
    return m
