"""What the YADE side takes from the core: `fineflow case CASE --initial-world FILE` validates
the case and exports its canonical form, id, dt and the world a run starts from (particles as a
snapshot; materials, the profile's mixed materials, walls' materials, vdW flags and motion as
JSON); `--contact-coefficients FILE` adds every contact's coefficients as the engine computes
them. Nothing here re-implements validation, generation or the model's formulas."""
import json
import os
import subprocess

from pipeline.snapshots import SnapshotError, read_snapshot

COEFFICIENTS_MAGIC = "# fineflow-contact-coefficients "
COEFFICIENT_COLUMNS = ["i", "j", "wall", "kn", "ks", "eta_n", "eta_s", "kr", "friction", "rolling_friction", "req",
                       "hamaker", "z0", "vdw_range"]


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
    """The world of an export: box and particles from its snapshot, the rest from its JSON."""
    w = info["initial_world"]
    try:
        snap = read_snapshot(w["file"])
    except (OSError, SnapshotError) as e:
        raise CaseFailure("the core's initial world: %s" % e)
    d = snap.data
    particles = [dict(id=int(d["id"][k]), species=int(d["species"][k]), radius=float(d["radius"][k]),
                      mass=float(d["mass"][k]), position=[float(d[c][k]) for c in "xyz"],
                      velocity=[float(d[c][k]) for c in ("vx", "vy", "vz")],
                      angular_velocity=[float(d[c][k]) for c in ("wx", "wy", "wz")]) for k in range(len(snap))]
    return dict(box=snap.header["box"], particles=particles, species=w["species"],
                wall_materials=w["wall_materials"], mixed_materials=w["mixed_materials"],
                wall_mixed_materials=w["wall_mixed_materials"], walls=[dict(wall) for wall in w["walls"]],
                gravity=w["gravity"])


def read_contact_coefficients(path):
    """`--contact-coefficients` (docs/formats.md): {(i, j): row} for particle pairs and
    {(i, wall): row} for particles on walls, each row a dict of the coefficient columns."""
    import numpy as np
    with open(path) as f:
        first = f.readline()
        if not first.startswith(COEFFICIENTS_MAGIC):
            raise CaseFailure("%s: line 1 does not start with %r" % (path, COEFFICIENTS_MAGIC.strip()))
        header = json.loads(first[len(COEFFICIENTS_MAGIC):])
        if header.get("format") != "fineflow-contact-coefficients" or header.get("version") != 1:
            raise CaseFailure("%s: format %r version %r; this reader knows fineflow-contact-coefficients version 1"
                              % (path, header.get("format"), header.get("version")))
        columns = f.readline().strip().split(",")
        if columns != COEFFICIENT_COLUMNS:
            raise CaseFailure("%s: line 2: columns %s, expected %s" % (path, columns, COEFFICIENT_COLUMNS))
        rows = np.loadtxt(f, delimiter=",", ndmin=2)
    pairs, walls = {}, {}
    names = COEFFICIENT_COLUMNS[3:]
    for r in rows:
        c = dict(zip(names, (float(v) for v in r[3:])))
        i, j, wall = int(r[0]), int(r[1]), int(r[2])
        if wall < 0:
            pairs[(i, j)] = c
        else:
            walls[(i, wall)] = c
    return pairs, walls


def work_files(work_dir, name):
    return os.path.join(work_dir, name + ".csv"), os.path.join(work_dir, name + "_coefficients.csv")
