# The bed snapshot as the reference codes of the benchmark (yade_bed.py, liggghts_bed.py) need it:
# fineflow_formats/snapshots.py reads the interchange format (docs/formats.md); this adds the checks the
# benchmarks rely on and turns the walls into axis-aligned planes. Errors exit with status 2.
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from fineflow_formats.snapshots import COLUMNS, SnapshotError, read_snapshot  # noqa: E402


def fail(script, msg):
    sys.stderr.write("%s: error: %s\n" % (script, msg))
    sys.exit(2)


def read_arguments(argv, script, usage):
    """The benchmark's arguments SNAPSHOT.csv STEPS DT (argv[0] is the script): returns
    (steps, dt, header, rows, planes), see read_bed."""
    if len(argv) != 4:
        fail(script, "usage: " + usage)
    try:
        steps, dt = int(argv[2]), float(argv[3])
    except ValueError:
        fail(script, "STEPS must be an integer and DT a number, got %r %r" % (argv[2], argv[3]))
    if steps <= 0 or not dt > 0 or not math.isfinite(dt):
        fail(script, "STEPS and DT must be positive and finite, got %r %r" % (argv[2], argv[3]))
    return (steps, dt) + read_bed(argv[1], script)


def read_bed(path, script):
    """Returns (header, rows, planes): rows as lists in COLUMNS order, planes as
    (wall name, axis, coordinate of the plane, sign of the inward normal, velocity) for each
    active wall."""
    try:
        snap = read_snapshot(path)
    except (OSError, SnapshotError, ValueError) as e:
        fail(script, "cannot read snapshot %r: %s" % (path, e))
    hdr = snap.header
    box = hdr.get("box") or {}
    if not all(len(box.get(k) or []) == 3 for k in ("lo", "hi", "periodic")):
        fail(script, "%s: header 'box' needs lo, hi and periodic with 3 entries each" % path)
    if not all(box["hi"][a] > box["lo"][a] for a in range(3)):
        fail(script, "%s: header 'box': hi must exceed lo on every axis, got %r %r" % (path, box["lo"], box["hi"]))
    if len(snap) == 0:
        fail(script, "%s: no particles" % path)
    rows = [list(r) for r in zip(*(snap.data[c].tolist() for c in COLUMNS))]
    for n, r in enumerate(rows, start=3):
        if not (r[2] > 0 and r[3] > 0):
            fail(script, "%s:%d: radius and mass must be positive" % (path, n))
    per = [bool(p) for p in box["periodic"]]
    planes = []
    for w in hdr.get("walls") or []:
        if not w.get("active", True):
            continue
        if w.get("type") != "plane":
            fail(script, "%s: wall %r: type %r not supported (plane only)" % (path, w.get("name"), w.get("type")))
        nrm, point = w.get("normal") or [], w.get("point") or []
        axes = [a for a in range(3) if abs(nrm[a]) > 1e-12] if len(nrm) == 3 else []
        if len(axes) != 1 or len(point) != 3:
            fail(script, "%s: wall %r: normal %r is not axis-aligned (or point missing)" % (path, w.get("name"), nrm))
        a = axes[0]
        if per[a]:
            fail(script, "%s: wall %r: normal along periodic axis %d" % (path, w.get("name"), a))
        velocity = [float(v) for v in (w.get("velocity") or (0.0, 0.0, 0.0))]
        planes.append((w.get("name"), a, float(point[a]), 1 if nrm[a] > 0 else -1, velocity))
    return hdr, rows, planes
