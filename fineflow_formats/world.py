"""The world a run starts from as `fineflow case CASE --initial-world FILE` exports it
(docs/formats.md): the particles and box in FILE (an interchange snapshot), the materials, the
profile's mixed materials, the walls with their materials, vdW flags and motion, and gravity in
the command's JSON answer, under "initial_world". The core is the writer; this is the one
reader (the YADE runner builds its scene from it)."""
from .snapshots import read_snapshot


def read_initial_world(export: dict) -> dict:
    """The world of an export (the JSON `fineflow case --initial-world` prints): box and
    particles (dicts of id, species, radius, mass, position, velocity, angular_velocity) from
    its snapshot, the rest from its JSON. A snapshot that cannot be read raises OSError or
    SnapshotError."""
    w = export["initial_world"]
    snap = read_snapshot(w["file"])
    d = snap.data
    particles = [dict(id=int(d["id"][k]), species=int(d["species"][k]), radius=float(d["radius"][k]),
                      mass=float(d["mass"][k]), position=[float(d[c][k]) for c in "xyz"],
                      velocity=[float(d[c][k]) for c in ("vx", "vy", "vz")],
                      angular_velocity=[float(d[c][k]) for c in ("wx", "wy", "wz")]) for k in range(len(snap))]
    return dict(box=snap.header["box"], particles=particles, species=w["species"],
                wall_materials=w["wall_materials"], mixed_materials=w["mixed_materials"],
                wall_mixed_materials=w["wall_mixed_materials"], walls=[dict(wall) for wall in w["walls"]],
                gravity=w["gravity"])
