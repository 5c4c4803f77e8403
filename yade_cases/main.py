"""The command line of yade_cases/run_case.py:

    yade -n -x yade_cases/run_case.py CASE.json OUT_DIR [--checkpoint-interval SECONDS] [--fineflow BINARY]
    yade -n -x yade_cases/run_case.py --resume OUT_DIR [--checkpoint-interval SECONDS] [--fineflow BINARY]
"""
import json
import os
import shutil
import subprocess
import sys
import tempfile
import traceback

from fineflow_formats import run_folder

from . import checkpoint, runners
from .export import CaseFailure, export_case, read_contact_coefficients, read_initial_world, work_files
from .run_folder import REPO, Output, RunRecord, utc_now
from .scene import Scene

USAGE = ("usage: yade -n -x yade_cases/run_case.py CASE.json OUT_DIR [--checkpoint-interval SECONDS] "
         "[--fineflow BINARY]\n"
         "       yade -n -x yade_cases/run_case.py --resume OUT_DIR [--checkpoint-interval SECONDS] "
         "[--fineflow BINARY]\n")
DEFAULT_CHECKPOINT_INTERVAL = 600.0  # s of wall time, as `fineflow run`


def parse(argv):
    """(case_file, out_dir, resume, interval, binary), or a message for bad arguments."""
    args = list(argv[1:])
    options = {"--fineflow": os.environ.get("FINEFLOW_BINARY", os.path.join(REPO, "build", "release", "fineflow")),
               "--checkpoint-interval": str(DEFAULT_CHECKPOINT_INTERVAL), "--resume": None}
    for name in options:
        if name in args:
            k = args.index(name)
            if k + 1 >= len(args):
                raise ValueError("%s needs a value" % name)
            options[name] = args[k + 1]
            del args[k:k + 2]
    try:
        interval = float(options["--checkpoint-interval"])
    except ValueError:
        interval = -1.0
    if not interval >= 0.0 or interval == float("inf"):
        raise ValueError("--checkpoint-interval: %r is not a number of seconds >= 0 (0: no checkpoints)"
                         % options["--checkpoint-interval"])
    if options["--resume"] is not None:
        if args:
            raise ValueError("--resume OUT_DIR takes no CASE or OUT_DIR besides")
        return None, options["--resume"], True, interval, options["--fineflow"]
    if len(args) != 2:
        raise ValueError("give CASE.json and OUT_DIR, or --resume OUT_DIR")
    return args[0], args[1], False, interval, options["--fineflow"]


def export(binary, case_file, work_dir):
    """The core's export, with the contact coefficients for the paper profile (the only one that
    needs them: N (N - 1) / 2 rows)."""
    world_file, coefficients_file = work_files(work_dir, "initial_world")
    info = export_case(binary, case_file, world_file)
    coefficients = None
    if info["canonical"]["model"]["profile"] == "paper":
        info = export_case(binary, case_file, world_file, coefficients_file)
        coefficients = read_contact_coefficients(coefficients_file)
    return info, read_initial_world(info), coefficients


def main(argv):
    try:
        case_file, out_dir, resume, interval, binary = parse(argv)
    except ValueError as e:
        sys.stderr.write("run_case.py: error: %s\n%s" % (e, USAGE))
        return 2
    if resume:
        if not os.path.exists(os.path.join(out_dir, "run.json")) or not os.path.exists(os.path.join(out_dir, "case.json")):
            sys.stderr.write("run_case.py: error: --resume %s: not a run folder (run.json and case.json needed)\n"
                             % out_dir)
            return 2
        previous = run_folder.read_run(out_dir)
        case_file = os.path.join(out_dir, "case.json")  # the canonical case: the same case id
    else:
        os.makedirs(out_dir, exist_ok=True)
    work_dir = tempfile.mkdtemp(prefix="run_case_")
    record = None
    try:
        cp = None
        info, world, coefficients = None, None, None
        if resume:
            info, world, coefficients = export(binary, case_file, work_dir)
            if previous.get("case_id") not in (None, info["case_id"]):
                raise CaseFailure("--resume %s: case.json hashes to %s, run.json says %s"
                                  % (out_dir, info["case_id"], previous.get("case_id")))
            cp = checkpoint.read_checkpoint(out_dir, info["case_id"])
            if cp is None:
                sys.stderr.write("run_case.py: %s has no checkpoint: the run starts again from the beginning\n" % out_dir)
                case_file = previous.get("case_file") if os.path.exists(previous.get("case_file") or "") else case_file
                checkpoint.remove_checkpoints(out_dir)
        record = RunRecord(out_dir, case_file, data=cp["record"] if cp else None)
        if cp is None and info is None:
            info, world, coefficients = export(binary, case_file, work_dir)
        c = info["canonical"]
        case_type = info["case_type"]
        mode = c.get("mode") if case_type == "adhesion" else None
        kind = mode if case_type == "adhesion" else case_type
        if cp is None:
            record.data.update(case_id=info["case_id"], case_type=case_type, seed=c.get("seed", 0),
                               model_profile=c["model"]["profile"], dt=info["dt"], dt_critical=info.get("dt_critical"))
            with open(os.path.join(out_dir, "case.json"), "w") as f:
                json.dump(c, f, indent=2, sort_keys=True)
                f.write("\n")
        else:
            record.data.setdefault("resumed", []).append(dict(step=cp["step"], at=utc_now()))
            sys.stderr.write("run_case.py: resuming %s from its checkpoint at step %d\n" % (out_dir, cp["step"]))
        record.write()
        out = Output(out_dir, record, state=cp["output"] if cp else None)
        if kind == "escape":
            scene = runners.run_escape(info, case_file, binary, out, record, work_dir)
        else:
            scene = Scene(info, world, coefficients)
            if cp is None:
                scene.build()
            else:
                checkpoint.load_scene_state(cp)
                scene.restore(cp["scene"])
            record.data.update(particles=len(scene.particles), walls_built=scene.wall_info)
            record.write()
            sys.stderr.write("run_case.py: %s case %s in YADE: %d particles, dt = %.3g s, profile %s\n"
                             % (case_type, info["case_id"], len(scene.particles), scene.dt, scene.profile))
            progress = checkpoint.Progress(cp["progress"] if cp else None)
            if kind in runners.CHECKPOINTED:
                out.segments = checkpoint.Segments(scene, out, record, progress, out_dir, work_dir, interval,
                                                   info["case_id"])
            runners.RUNNERS[kind](runners.Run(scene, out, record, info, progress))
        out.finish(scene)
        if c["output"]["vtk"]:
            # ParaView files from the snapshots, by the core's own writer (as `fineflow run` writes them)
            record.write()
            p = subprocess.run([binary, "vtk", out_dir], capture_output=True, text=True)
            if p.returncode != 0:
                raise CaseFailure("fineflow vtk %s: %s" % (out_dir, (p.stderr or p.stdout).strip()))
        checkpoint.remove_checkpoints(out_dir)
        record.finish("completed")
        sys.stdout.write("run_case.py: %s case %s completed in YADE: %d steps, %.4g particle-steps/s, stages %s, "
                         "run record %s\n" % (case_type, info["case_id"], record.data["steps"],
                                              record.data["particle_steps_per_second"], " ".join(out.stages),
                                              record.file))
        return 0
    except CaseFailure as e:
        if record is not None:
            record.finish("failed", str(e))
        sys.stderr.write("run_case.py: error: %s\n" % e)
        return 2
    except Exception as e:  # a failed run never looks complete
        if record is not None:
            record.finish("failed", "%s: %s" % (type(e).__name__, e))
        traceback.print_exc()
        return 2
    finally:
        shutil.rmtree(work_dir, ignore_errors=True)
