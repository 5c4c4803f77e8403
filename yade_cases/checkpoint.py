"""Checkpoints of a YADE run and the resume from them (yade_cases/README.md, "Checkpoints").

A run is cut into segments of SEGMENT_STEPS steps. At every boundary the scene is saved with
YADE's own O.save (binary: every body, interaction, contact state and engine, doubles exact) and
loaded back with O.load, whether or not a checkpoint is due, so a run that resumes from a saved
boundary continues exactly as one that passed it: what O.load rebuilds (the collider's sort
lists, the engines' objects) is rebuilt at the same steps in both. A checkpoint is the boundary's
saved scene kept in the run folder plus checkpoint.json: the Python side (walls' activity and
motion, gravity, body maps, the paper engines' contact bookkeeping), the runner's progress, the
run folder's stage list and series length, and run.json's data."""
import glob
import json
import os
import time

from fineflow_formats.run_folder import write_json

from .export import CaseFailure
from .run_folder import code_version

SEGMENT_STEPS = 20000
FORMAT, VERSION = "fineflow-yade-checkpoint", 1
CHECKPOINT = "checkpoint.json"


class Progress:
    """Where a runner is: the actions it has done (a stage written, a wall removed) and the
    variables of its phases (start step and time of a settling phase, a blade's stage count).
    A resumed runner runs its code again from the top and skips what is done."""

    def __init__(self, saved=None):
        self.done = set(saved["done"]) if saved else set()
        self.vars = dict(saved["vars"]) if saved else {}

    def first(self, action):
        """True the first time an action comes up (and marks it done); False on a resume past it."""
        if action in self.done:
            return False
        self.done.add(action)
        return True

    def state(self):
        return dict(done=sorted(self.done), vars=self.vars)


class Segments:
    """The segment boundaries of a scene's run, and the checkpoints written at them: at the
    first boundary after `interval` seconds of wall time (0: none)."""

    def __init__(self, scene, out, record, progress, out_dir, work_dir, interval, case_id):
        self.scene, self.out, self.record, self.progress = scene, out, record, progress
        self.out_dir, self.work_dir, self.interval, self.case_id = out_dir, work_dir, interval, case_id
        self.last = time.monotonic()
        self.written = 0

    @staticmethod
    def steps_to_boundary(step):
        return SEGMENT_STEPS - step % SEGMENT_STEPS

    @staticmethod
    def at_boundary(step):
        return step % SEGMENT_STEPS == 0

    def boundary(self):
        O = self.scene.O
        due = self.interval > 0 and time.monotonic() - self.last >= self.interval
        state_file = os.path.join(self.out_dir if due else self.work_dir,
                                  "checkpoint_%d.yade" % O.iter if due else "segment.yade")
        physics = self.scene.physics.state() if self.scene.physics is not None else None
        O.save(state_file)
        O.load(state_file)
        self.scene.reloaded(physics)
        if due:
            self.write(state_file)
            self.last = time.monotonic()

    def write(self, state_file):
        from yade import config
        O = self.scene.O
        write_json(os.path.join(self.out_dir, CHECKPOINT), dict(
            format=FORMAT, version=VERSION, case_id=self.case_id, code_version=code_version(),
            yade_version=str(config.version), step=O.iter, time=O.time, yade_state=os.path.basename(state_file),
            scene=self.scene.state(), progress=self.progress.state(), output=self.out.state(),
            record=dict(self.record.data, wall_seconds_before_resume=self.record.wall_so_far())))
        for old in glob.glob(os.path.join(self.out_dir, "checkpoint_*.yade")):
            if old != state_file:
                os.remove(old)
        self.written += 1
        self.record.data["checkpoints_written"] = self.record.data.get("checkpoints_written", 0) + 1
        self.record.write()


def read_checkpoint(out_dir, case_id):
    """checkpoint.json of a run folder, checked against the case and the code; None without one."""
    path = os.path.join(out_dir, CHECKPOINT)
    if not os.path.exists(path):
        return None
    try:
        with open(path) as f:
            cp = json.load(f)
    except (OSError, ValueError) as e:
        raise CaseFailure("%s: not a checkpoint (%s)" % (path, e))
    from yade import config
    checks = [("format", FORMAT), ("version", VERSION), ("case_id", case_id), ("code_version", code_version()),
              ("yade_version", str(config.version))]
    for key, expected in checks:
        if cp.get(key) != expected:
            raise CaseFailure("%s: $.%s is %r, this run needs %r (a resume is exact only with the same case, "
                              "code and YADE)" % (path, key, cp.get(key), expected))
    state = os.path.join(out_dir, cp["yade_state"])
    if not os.path.exists(state):
        raise CaseFailure("%s: $.yade_state: %s is missing" % (path, state))
    cp["yade_state_file"] = state
    return cp


def load_scene_state(cp):
    from yade import O
    O.load(cp["yade_state_file"])
    if O.iter != cp["step"]:
        raise CaseFailure("%s holds step %d, checkpoint.json step %d" % (cp["yade_state_file"], O.iter, cp["step"]))


def remove_checkpoints(out_dir):
    """A completed run needs no checkpoint (as `fineflow run`)."""
    for f in glob.glob(os.path.join(out_dir, "checkpoint_*.yade")) + [os.path.join(out_dir, CHECKPOINT)]:
        if os.path.exists(f):
            os.remove(f)
