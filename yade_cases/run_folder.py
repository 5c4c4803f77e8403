"""The run folder as `fineflow run` writes it (docs/formats.md): run.json, case.json,
snapshots/<stage>.csv and series.csv; run.json and the snapshots through fineflow_formats, the
one Python writer of each."""
import os
import socket
import subprocess
import sys
import time

from fineflow_formats.run_folder import write_json
from fineflow_formats.snapshots import write_snapshot

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
SERIES_COLUMNS = ("time,step,kinetic_translational,kinetic_rotational,gravitational,elastic_normal,"
                  "elastic_shear,elastic_rolling,vdw_potential,dissipated_normal_dashpot,"
                  "dissipated_shear_dashpot,dissipated_sliding,dissipated_rolling,wall_work,balance")


def utc_now():
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())


def git(*args):
    try:
        return subprocess.run(["git", "-C", REPO] + list(args), capture_output=True, text=True,
                              timeout=20).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ""


def code_version():
    return git("describe", "--always", "--dirty", "--tags", "--abbrev=12") or "unknown"  # as cmake/version.cmake


class RunRecord:
    """run.json, rewritten atomically at each change (as core/io/provenance.cpp does)."""

    def __init__(self, out_dir, case_file, data=None):
        from yade import config, O
        self.file = os.path.join(out_dir, "run.json")
        self.t0 = time.monotonic()
        if data is None:
            status = git("status", "--porcelain", "--untracked-files=no")
            data = dict(solver="yade", solver_version=str(config.version), code_version=code_version(),
                        commit=git("rev-parse", "HEAD") or "unknown", dirty=bool(status),
                        build_type="yade " + str(config.version) + " (Debian package)",
                        compiler="python " + sys.version.split()[0], host=socket.gethostname(),
                        threads=O.numThreads, case_file=case_file, start=utc_now())
        self.data = data
        self.data.update(status="running", error=None)
        self.write()

    def write(self):
        write_json(self.file, self.data)

    def wall_so_far(self):
        """Wall seconds over every segment of the run: those before its last resume (kept in the
        checkpoint's record) and this segment's."""
        return self.data.get("wall_seconds_before_resume", 0.0) + time.monotonic() - self.t0

    def finish(self, status, error=None):
        self.data.update(status=status, error=error, end=utc_now(), wall_seconds=self.wall_so_far())
        self.write()


class Output:
    """The run folder's stages: a snapshot and a series row each, the list kept in run.json (as
    the core's StageLog), and the steps and compute time of every engine that ran. Steps run
    through `run_to`, which stops at every segment boundary (checkpoint.py)."""

    def __init__(self, out_dir, record, state=None):
        self.dir, self.record = out_dir, record
        os.makedirs(os.path.join(out_dir, "snapshots"), exist_ok=True)
        self.series_file = os.path.join(out_dir, "series.csv")
        if state is None:
            self.series = open(self.series_file, "w")
            self.series.write(SERIES_COLUMNS + "\n")
            self.stages, self.compute, self.steps, self.particle_steps = [], 0.0, 0, 0.0
        else:  # a resume: series.csv back to what it held at the checkpoint
            self.series = open(self.series_file, "r+")
            self.series.truncate(state["series_bytes"])
            self.series.seek(state["series_bytes"])
            self.stages, self.compute = list(state["stages"]), state["compute"]
            self.steps, self.particle_steps = state["steps"], state["particle_steps"]
        self.series.flush()
        self.segments = None  # checkpoint.Segments of the scene running, if any
        self.last_print = time.monotonic()

    def state(self):
        self.series.flush()
        return dict(series_bytes=self.series.tell(), stages=self.stages, compute=self.compute, steps=self.steps,
                    particle_steps=self.particle_steps)

    def stage(self, scene, name):
        header = scene.snapshot_header(name)
        write_snapshot(os.path.join(self.dir, "snapshots", name + ".csv"), header, scene.snapshot_rows())
        self.sample(scene)
        self.stages.append(name)
        self.record.data["stages"] = self.stages
        self.record.write()

    def sample(self, scene):
        O = scene.O
        self.series.write(",".join(["%.17g" % O.time, str(O.iter)] + ["%.17g" % v for v in scene.energies()]) + "\n")
        self.series.flush()

    def run_to(self, scene, target, label=""):
        """Steps until O.iter == target (wall motion handled by Scene.advance), stopping at the
        segment boundaries on the way."""
        while scene.O.iter < target:
            n = target - scene.O.iter
            if self.segments is not None:
                n = min(n, self.segments.steps_to_boundary(scene.O.iter))
            t0 = time.perf_counter()
            done = 0
            while done < n:
                done += scene.advance(n - done)
            self.compute += time.perf_counter() - t0
            self.steps += n
            self.particle_steps += n * len(scene.particles)
            if time.monotonic() - self.last_print > 5.0:
                self.last_print = time.monotonic()
                sys.stderr.write("[yade %s] step %d, t = %.4g s, %.3g particle-steps/s\n"
                                 % (label, scene.O.iter, scene.O.time, self.particle_steps / max(self.compute, 1e-9)))
            if self.segments is not None and self.segments.at_boundary(scene.O.iter):
                self.segments.boundary()

    def run(self, scene, n, label=""):
        self.run_to(scene, scene.O.iter + n, label)

    def finish(self, scene):
        self.series.close()
        self.record.data.update(steps=self.steps, simulated_time=scene.O.time, compute_seconds=self.compute,
                                stages=self.stages,
                                particle_steps_per_second=self.particle_steps / self.compute if self.compute > 0 else 0.0)
