# Helpers of the cross-code tests: run one case file through `fineflow run` and through
# yade_cases/run_case.py, read both run folders back (fineflow_formats/snapshots.py, the one
# Python reader of the interchange format) and measure them with `fineflow metrics`.
import json, math, os, subprocess, sys

SOURCE = os.environ.get("FINEFLOW_SOURCE_DIR", os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
sys.path.insert(0, SOURCE)
from fineflow_formats.run_folder import read_metrics, read_run  # noqa: E402
from fineflow_formats.snapshots import read_snapshot, snapshot_path  # noqa: E402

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


def yade_command(*args):
    return ["yade", "-n", "-j", "1", "-x", RUN_CASE] + list(args)


def yade_env():
    return dict(os.environ, FINEFLOW_BINARY=BINARY, OMP_NUM_THREADS="1")


def run_yade(case_file, out_dir, *options):
    p = subprocess.run(yade_command(case_file, out_dir, *options), capture_output=True, text=True, timeout=900,
                       env=yade_env())
    run = read_run(out_dir)
    assert run["status"] == "completed", "run_case.py failed: %s\n%s" % (run.get("error"), p.stderr[-3000:])
    return RunFolder(out_dir)


class RunFolder:
    def __init__(self, path):
        self.path = path
        self.run = read_run(path)

    def snapshot(self, stage):
        s = read_snapshot(snapshot_path(self.path, stage))
        return s.header, s.data

    def metrics(self):
        """`fineflow metrics` of the folder: (metrics.json, {(name, stage): value})."""
        p = subprocess.run([BINARY, "metrics", self.path], capture_output=True, text=True, timeout=300)
        assert p.returncode == 0, "fineflow metrics refused the run folder: " + p.stderr[-2000:]
        doc = read_metrics(self.path)
        return doc, {(m["name"], m["stage"]): m["value"] for m in doc["metrics"]}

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
