# YADE reference benchmark: time a settled particle bed loaded from a fineflow snapshot.
#
# Usage (headless, single thread):
#   yade -j 1 -n -x bench/yade_bed.py SNAPSHOT.csv STEPS DT
# SNAPSHOT.csv is in the interchange format of docs/formats.md (read by bench/bed_snapshot.py).
# After a warm-up of min(200, STEPS//10) steps, exactly STEPS steps are timed and one line is
# printed last on stdout:
#   YADE_BENCH {"particles", "steps", "dt", "wall_seconds", "particle_steps_per_second",
#               "yade_version", "threads", "contacts", "max_z_drift"}
# Diagnostics go to stderr; bad input exits with status 2.
#
# Contact law: YADE's Law2_ScGeom_ViscElPhys_Basic with ViscElMat (young, poisson, en given;
# kn/ks/cn/cs left unset), via Ip2_ViscElMat_ViscElMat_ViscElPhys. In that mode YADE 2023.02a sets
#   per body kn_i = 2 E R_i, ks_i = poisson * kn_i, contact kn = kn_1 kn_2 / (kn_1 + kn_2),
#   i.e. sphere-sphere kn = 2 E R1 R2 / (R1 + R2) and ks = 0.5 kn (poisson = 0.5 is the ratio ks/kn,
#   not a true Poisson ratio); cn is solved per contact (Schwager & Poeschel 2007, eq. 21) so that
#   a binary collision of reduced mass m1 m2/(m1+m2) has restitution en, with the normal force clamped
#   to be non-attractive; cs = 0 (et is ignored in this mode: no tangential damping);
#   Coulomb friction tan(phi) = 0.35 on the elastic shear spring. All species share this material;
#   each particle keeps the snapshot's mass (inertia 2/5 m r^2), i.e. rho = m / (4/3 pi r^3).
# Walls: Ip2 treats a wall as a sphere of the particle's radius (kn = E R with the particles'
# material) and a massless wall as having the particle's mass (cn solved for m/2: en ~ 0.69). To get
# the half-space limit of the series formula, kn = 2 E R, and en = 0.6 on walls, walls get a material
# with a 1e6 times larger young, and the (fixed, non-dynamic) wall bodies a mass >> a particle's.
#
# Periodicity: YADE cells are periodic on all three axes. A non-periodic axis gets a cell longer
# than the domain by a margin on each side (the walls bound the domain), coordinates are shifted so
# that the domain sits inside the cell, and the collider has allowBiggerThanPeriod=True. Each plane
# wall is a thin fixed Box whose face is the plane, spanning 100 periods along periodic axes and
# (almost) the whole cell along the others. Two YADE 2023.02a collider traps shape this:
#  - an infinite Wall body hangs the periodic insertion sort (InsertionSortCollider::insertionSortPeri)
#    as soon as a particle crosses a cell boundary, so Wall is unusable in a periodic cell;
#  - the initial contact search walks along sortAxis only and misses pairs with a body whose bounds
#    exceed the period along that axis, so sortAxis must be a non-periodic axis and the boxes finite
#    along it (else particles resting on a wall at load time fall through it).
import json, math, os, sys, time

# under `yade -x`, __file__ is the yade launcher and sys.argv[0] this script
sys.path.insert(0, os.path.dirname(os.path.abspath(sys.argv[0])))
from bed_snapshot import fail as _fail, read_arguments  # noqa: E402

E_C, POISSON, EN, MU, RHO = 10e6, 0.5, 0.6, 0.35, 5500.0
WALL_YOUNG_FACTOR, WALL_MASS = 1e6, 1.0   # wall kn -> half space; reduced mass -> particle mass
WALL_EXTENT = 100.0                       # wall box half extents along the plane, in cell sizes
SCRIPT = "yade_bed.py"


def fail(msg):
    _fail(SCRIPT, msg)


def main(argv):
    steps, dt, hdr, rows, walls = read_arguments(argv, SCRIPT, "yade -j 1 -n -x yade_bed.py SNAPSHOT.csv STEPS DT")
    lo, hi, per = hdr["box"]["lo"], hdr["box"]["hi"], [bool(p) for p in hdr["box"]["periodic"]]
    rmax = max(r[2] for r in rows)

    # cell: periodic axes keep their period; others get the particle extent plus a margin
    shift, size = [0.0] * 3, [0.0] * 3
    for a in range(3):
        if per[a]:
            shift[a], size[a] = -lo[a], hi[a] - lo[a]
        else:
            a_lo = min([lo[a]] + [r[4 + a] - r[2] for r in rows])
            a_hi = max([hi[a]] + [r[4 + a] + r[2] for r in rows])
            margin = max(10 * rmax, 0.5 * (a_hi - a_lo))
            shift[a], size[a] = margin - a_lo, a_hi - a_lo + 2 * margin
        if not size[a] > 0:
            fail("box has non-positive extent on axis %d" % a)

    from yade import O, utils, config
    from yade.wrapper import (ViscElMat, ForceResetter, InsertionSortCollider, Bo1_Sphere_Aabb,
                              Bo1_Box_Aabb, InteractionLoop, Ig2_Sphere_Sphere_ScGeom,
                              Ig2_Box_Sphere_ScGeom, Ip2_ViscElMat_ViscElMat_ViscElPhys,
                              Law2_ScGeom_ViscElPhys_Basic, NewtonIntegrator)
    mat = dict(poisson=POISSON, en=EN, frictionAngle=math.atan(MU), density=RHO)
    pmat = O.materials.append(ViscElMat(young=E_C, label="particles", **mat))
    wmat = O.materials.append(ViscElMat(young=E_C * WALL_YOUNG_FACTOR, label="walls", **mat))
    periodic = any(per)
    if periodic:
        O.periodic = True
        O.cell.setBox(*size)

    planes = []   # (axis, coordinate in the cell, sign of the inward normal)
    for _, a, coordinate, sign, velocity in walls:
        c0 = coordinate + shift[a]
        planes.append((a, c0, sign))
        half = [WALL_EXTENT * size[k] if per[k] else 0.45 * size[k] for k in range(3)]
        center = [0.5 * size[k] for k in range(3)]
        half[a] = 2 * rmax                      # thickness 4 rmax, well inside the cell margin
        center[a] = c0 - sign * half[a]         # the face on the particles' side is the plane
        b = utils.box(tuple(center), tuple(half), fixed=True, material=wmat)
        b.state.mass = WALL_MASS
        b.state.vel = tuple(velocity)
        O.bodies.append(b)

    z0 = {}
    for r in rows:
        pos = tuple(r[4 + a] + shift[a] for a in range(3))
        b = utils.sphere(pos, r[2], material=pmat)
        b.state.mass = r[3]                    # rho = m / (4/3 pi r^3), per particle
        b.state.inertia = (0.4 * r[3] * r[2] ** 2,) * 3
        b.state.vel, b.state.angVel = tuple(r[7:10]), tuple(r[10:13])
        z0[O.bodies.append(b)] = pos[2]

    O.engines = [
        ForceResetter(),
        InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Box_Aabb()], allowBiggerThanPeriod=True,
                              sortAxis=per.index(False) if False in per else 0),
        InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Box_Sphere_ScGeom()],
                        [Ip2_ViscElMat_ViscElMat_ViscElPhys()], [Law2_ScGeom_ViscElPhys_Basic()]),
        NewtonIntegrator(damping=0, gravity=(0, 0, -9.81)),
    ]
    O.dt = dt

    warm = min(200, steps // 10)
    if warm:
        O.run(warm, True)
    t0, cpu0 = time.perf_counter(), time.process_time()
    O.run(steps, True)
    wall, cpu = time.perf_counter() - t0, time.process_time() - cpu0

    ids = list(z0)
    drift = max(abs(O.bodies[i].state.pos[2] - z0[i]) for i in ids)
    real = [i for i in O.interactions if i.isReal]
    across = sum(1 for i in real if any(i.cellDist[a] != 0 for a in range(3)))
    walls = sum(1 for i in real if i.id1 not in z0 or i.id2 not in z0)
    escaped = sum(1 for i in ids if any(sign * (O.bodies[i].state.pos[a] - c) < 0
                                        for a, c, sign in planes))
    coll = O.engines[1]
    sys.stderr.write("yade_bed.py: cell %s, shift %s; verletDist=%g, collider reinits=%d; %d contacts "
                     "(%d with walls, %d across periodic boundaries); %d particle centres behind a wall; "
                     "timed loop %.3f s wall, %.3f s process CPU\n"
                     % (size, shift, coll.verletDist, coll.numReinit, len(real), walls, across, escaped,
                        wall, cpu))
    out = dict(particles=len(ids), steps=steps, dt=dt, wall_seconds=wall,
               particle_steps_per_second=len(ids) * steps / wall if wall > 0 else None,
               yade_version=str(config.version), threads=O.numThreads, contacts=len(real),
               max_z_drift=drift)
    sys.stdout.write("YADE_BENCH " + json.dumps(out) + "\n")
    sys.stdout.flush()


main(sys.argv)
