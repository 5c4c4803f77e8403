"""What the YADE side takes from the core: `fineflow case CASE --initial-world FILE` validates
the case and exports its canonical form, id, dt and the world a run starts from (particles as a
snapshot; materials, the profile's mixed materials, walls' materials, vdW flags and motion as
JSON); `--contact-coefficients FILE` adds every contact's coefficients as the engine computes
them. Nothing here re-implements validation, generation or the model's formulas."""
import json
import os
import subprocess

from fineflow_formats import coefficients, world
from fineflow_formats.snapshots import SnapshotError


class CaseFailure(Exception):
    """A case the YADE runner cannot run, or a core command that failed: run.json records it."""


def export_case(binary, case_file, world_file, coefficients_file=None):
    """The core's export of `case_file` (docs/case_files.md): the JSON `fineflow case` prints."""
    command = [binary, "case", case_file, "--initial-world", world_file]
    if coefficients_file:
        command += ["--contact-coefficients", coefficients_file]
    try:
        p = subprocess.run(command, capture_output=True, text=True, timeout=600)
    except OSError as e:
        raise CaseFailure("cannot run the fineflow binary %r (set --fineflow or FINEFLOW_BINARY): %s" % (binary, e))
    if p.returncode != 0:
        raise CaseFailure((p.stderr.strip() or p.stdout.strip()).replace("fineflow: error: ", ""))
    return json.loads(p.stdout)


def read_initial_world(info):
    """The world of an export (fineflow_formats/world.py), a CaseFailure when its snapshot
    cannot be read."""
    try:
        return world.read_initial_world(info)
    except (OSError, SnapshotError) as e:
        raise CaseFailure("the core's initial world: %s" % e)


def read_contact_coefficients(path):
    """`--contact-coefficients` (fineflow_formats/coefficients.py): {(i, j): row} for particle
    pairs and {(i, wall): row} for particles on walls; a file of another format is a CaseFailure."""
    try:
        return coefficients.read_contact_coefficients(path)
    except coefficients.CoefficientsError as e:
        raise CaseFailure(str(e))


def work_files(work_dir, name):
    return os.path.join(work_dir, name + ".csv"), os.path.join(work_dir, name + "_coefficients.csv")
