# LIGGGHTS reference benchmark: time a settled particle bed loaded from a fineflow snapshot.
#
# Usage (serial, one process, no mpirun: the Debian binary runs as an MPI singleton):
#   /usr/bin/python3 bench/liggghts_bed.py SNAPSHOT.csv STEPS DT
# SNAPSHOT.csv is in the interchange format of docs/formats.md (read by bench/bed_snapshot.py).
# The script writes a LIGGGHTS data file and input script into a temporary directory and runs
# `liggghts` (LIGGGHTS-PUBLIC 3.8, Debian package) there: a warm-up of min(200, STEPS//10) steps,
# then exactly STEPS timed steps. One line is printed last on stdout:
#   LIGGGHTS_BENCH {"particles", "steps", "dt", "wall_seconds", "particle_steps_per_second",
#                   "liggghts_version", "threads", "contacts", "wall_contacts", "max_z_drift"}
# wall_seconds is LIGGGHTS' own "Loop time" of the timed run (setup and output excluded).
# Diagnostics go to stderr; bad input exits with status 2, a failed LIGGGHTS run with status 1.
#
# Contact law: the closest LIGGGHTS 3.8 has to the paper model without vdW (docs/model.md):
#   pair_style gran model hooke/stiffness tangential history rolling_friction epsd2
# - normal: linear spring-dashpot Fn = kn delta_n - gamman m_eff v_n (absolute_damping off: gamman
#   is per unit effective mass; limitForce off, so the dashpot may pull near separation, as the
#   paper model's "full" dashpot does);
# - tangential history: incremental shear spring kt, projected into the tangent plane each step,
#   Coulomb cap mu |Fn|, shear dashpot gammat m_eff v_t only while sticking (the paper model's
#   PFC convention);
# - rolling_friction epsd2: incremental rolling spring kr = kt Reff^2 capped at mu_r Reff |Fn|,
#   no rolling dashpot: the paper model's rrlinear law.
# LIGGGHTS takes one kn per pair of atom types, whereas the paper model's kn = 2 E_c (Ra + Rb)
# grows with size. All particles are type 1, with the constants of a pair of two particles of the
# snapshot's mass median diameter d50 (89 um for the baseline powder). The walls are atom type 2,
# so that wall contacts get their own values; the paper model's wall kn = 4 E_c R is, for R = R50,
# the same kn. Every constant is the core's: `fineflow case --contact-coefficients` of a scene with
# two d50 particles (default material) and a plane gives kn, ks, eta_n, eta_s, mu and mu_r of the
# pair and of a particle on the plane (the core's mixing, Eq. 1-7 and Eq. 5's damping ratio), and
# hooke/stiffness takes the dashpots per unit mass: gamman = eta_n / m_c, gammat = eta_s / m_c
# (m_c = m50/2 between particles, m50 on a wall). The binary is $FINEFLOW_BINARY, else
# build/release/fineflow.
# Other sizes differ from the core: a pair's spring is stiffer (small) or softer (large) and its
# restitution differs (the damping ratio scales as sqrt(m_eff / m_c)); the work per contact, which
# is what the benchmark times, does not. Each particle keeps the snapshot's mass (density
# m / (4/3 pi r^3), inertia 2/5 m r^2), velocity and spin; the contact history starts empty, as
# in the YADE run.
#
# Geometry: boundary f p f (periodic in y with the snapshot's period), each snapshot plane wall a
# `fix wall/gran ... primitive type 2 xplane|zplane`, gravity 9.81 m/s^2 along -z, fix nve/sphere,
# timestep DT. Neighbour list: skin 0.25 x the smallest radius (the core's default), rebuilt when
# an atom has moved half the skin (neigh_modify delay 0 every 1 check yes, the core's criterion),
# bins of LIGGGHTS' default size. newton off and communicate single vel yes as LIGGGHTS' granular
# examples use them.
# contacts counts particle pairs within contact at the end of the run (compute contact/atom),
# wall_contacts the particle-wall overlaps; max_z_drift is the largest |dz| of a particle between
# loading and the end (compute displace/atom), as in yade_bed.py.
import json, math, os, re, subprocess, sys, tempfile

from bed_snapshot import fail as _fail, read_arguments
from fineflow_formats.snapshots import read_snapshot

SCRIPT = "liggghts_bed.py"
GRAVITY = 9.81
BINARY = "liggghts"
REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FINEFLOW = os.environ.get("FINEFLOW_BINARY", os.path.join(REPO, "build", "release", "fineflow"))
THERMO = ["step", "atoms", "c_contact_sum", "c_wall_contact_sum", "c_dz_max", "c_dz_min"]


def fail(msg):
    _fail(SCRIPT, msg)


def mass_median(rows):
    """(radius, mass) of the particle at which the cumulative mass over increasing size passes 1/2."""
    by_size = sorted(rows, key=lambda r: r[2])
    half, total = 0.5 * sum(r[3] for r in by_size), 0.0
    for r in by_size:
        total += r[3]
        if total >= half:
            return r[2], r[3]
    return by_size[-1][2], by_size[-1][3]


def core_coefficients(r50, m50):
    """The core's contact coefficients (`fineflow case --contact-coefficients`, the engine's own
    mixing and Eq. 1-7 with Eq. 5's damping ratio) of two particles of radius r50 and of one of
    them on a plane, for the default material of a case: no copy of the model here."""
    with tempfile.TemporaryDirectory(prefix="liggghts_bed_core_") as tmp:
        case = {"case_type": "scene", "duration": 1e-6, "output": {"vtk": False},
                "domain": {"lo": [-10 * r50] * 3, "hi": [10 * r50] * 3},
                "walls": [{"name": "floor", "type": "plane", "point": [0, 0, -5 * r50], "normal": [0, 0, 1]}],
                "particles": [{"radius": r50, "position": [-1.5 * r50, 0, 0]},
                              {"radius": r50, "position": [1.5 * r50, 0, 0]}]}
        with open(os.path.join(tmp, "case.json"), "w") as f:
            json.dump(case, f)
        world, table = os.path.join(tmp, "world.csv"), os.path.join(tmp, "coefficients.csv")
        try:
            p = subprocess.run([FINEFLOW, "case", os.path.join(tmp, "case.json"), "--initial-world", world,
                                "--contact-coefficients", table], capture_output=True, text=True)
        except OSError as e:
            fail("cannot run %s (set FINEFLOW_BINARY): %s" % (FINEFLOW, e))
        if p.returncode != 0:
            fail("fineflow case: %s" % (p.stderr or p.stdout).strip())
        mass = read_snapshot(world).data["mass"][0]
        with open(table) as f:
            f.readline()
            columns = f.readline().strip().split(",")
            rows = [dict(zip(columns, map(float, line.split(",")))) for line in f if line.strip()]
    pair = next(r for r in rows if r["wall"] < 0)
    wall = next(r for r in rows if r["wall"] >= 0)
    if abs(mass / m50 - 1) > 1e-6:
        sys.stderr.write("%s: the snapshot's d50 particle has mass %.6g kg, the core's material %.6g kg; "
                         "the dashpots are those of the core's\n" % (SCRIPT, m50, mass))
    return pair, wall, mass


def contact_parameters(rows):
    r50, m50 = mass_median(rows)
    pair, wall, mass = core_coefficients(r50, m50)
    if pair["kn"] != wall["kn"] or pair["ks"] != wall["ks"]:
        fail("the core gives a d50 pair kn %r, ks %r and a d50 particle on a wall kn %r, ks %r: this script "
             "needs them equal (one type-pair stiffness)" % (pair["kn"], pair["ks"], wall["kn"], wall["ks"]))
    m_pair, m_wall = 0.5 * mass, mass  # reduced masses: two d50 particles; one on a wall
    return dict(d50=2 * r50, m50=m50, kn=pair["kn"], kt=pair["ks"],
                gamman=(pair["eta_n"] / m_pair, wall["eta_n"] / m_wall),
                gammat=(pair["eta_s"] / m_pair, wall["eta_s"] / m_wall),
                friction=pair["friction"], rolling_friction=pair["rolling_friction"])


def num(x):
    return repr(float(x))  # the shortest text that reads back as the same double


def type_pair_matrix(pp, pw):
    """2 x 2 per-type-pair values: type 1 particles, type 2 walls (the wall-wall entry is unused)."""
    return " ".join(map(num, (pp, pw, pw, pw)))


def write_data(path, hdr, rows):
    lo, hi = hdr["box"]["lo"], hdr["box"]["hi"]
    with open(path, "w") as f:
        f.write("LIGGGHTS data file: fineflow bench bed\n\n%d atoms\n2 atom types\n\n" % len(rows))
        for a, name in enumerate("xyz"):
            f.write("%.17g %.17g %slo %shi\n" % (lo[a], hi[a], name, name))
        f.write("\nAtoms\n\n")
        for n, r in enumerate(rows, start=1):   # id type diameter density x y z
            rho = r[3] / (4.0 / 3.0 * math.pi * r[2] ** 3)
            f.write("%d 1 %.17g %.17g %.17g %.17g %.17g\n" % (n, 2 * r[2], rho, r[4], r[5], r[6]))
        f.write("\nVelocities\n\n")
        for n, r in enumerate(rows, start=1):   # id vx vy vz wx wy wz
            f.write("%d %.17g %.17g %.17g %.17g %.17g %.17g\n" % ((n,) + tuple(r[7:13])))


def input_script(data_file, planes, params, skin, dt, warm, steps):
    law = "model hooke/stiffness tangential history rolling_friction epsd2"
    walls = []
    for name, axis, coordinate, _, _ in planes:
        walls.append("fix wall_%s all wall/gran %s primitive type 2 %splane %s"
                     % (re.sub(r"\W", "_", str(name)), law, "xyz"[axis], num(coordinate)))
    mats = [("kn", params["kn"], params["kn"]), ("kt", params["kt"], params["kt"]),
            ("gamman",) + params["gamman"], ("gammat",) + params["gammat"],
            ("coefficientFriction", params["friction"], params["friction"]),
            ("coefficientRollingFriction", params["rolling_friction"], params["rolling_friction"])]
    lines = [
        "atom_style granular",
        "atom_modify map array",
        "boundary f p f",
        "newton off",
        "communicate single vel yes",
        "units si",
        "read_data %s" % data_file,
        "neighbor %s bin" % num(skin),
        "neigh_modify delay 0 every 1 check yes",
    ] + ["fix m_%s all property/global %s peratomtypepair 2 %s" % (k, k, type_pair_matrix(pp, pw))
         for k, pp, pw in mats] + [
        "pair_style gran %s" % law,
        "pair_coeff * *",
        "timestep %s" % num(dt),
        "fix gravity all gravity %s vector 0.0 0.0 -1.0" % num(GRAVITY),
    ] + walls + [
        "fix integrate all nve/sphere",
        # set before the warm-up: the drift is measured from loading, as in yade_bed.py
        "compute displacement all displace/atom",
        "compute dz_max all reduce max c_displacement[3]",
        "compute dz_min all reduce min c_displacement[3]",
        "compute contacts all contact/atom",
        "compute contact_sum all reduce sum c_contacts",
        "compute radius all property/atom radius",
        "variable touches_wall atom %s" % "+".join(
            "(%s%s%s%sc_radius)" % ("xyz"[a], "<" if sign > 0 else ">", num(c), "+" if sign > 0 else "-")
            for _, a, c, sign, _ in planes),
        "compute wall_contact_sum all reduce sum v_touches_wall",
        "thermo_style custom " + " ".join(THERMO),
        "thermo_modify norm no lost error",
    ]
    if warm:
        lines += ["thermo %d" % warm, "run %d" % warm]
    lines += ["thermo %d" % steps, "run %d" % steps]
    return "\n".join(lines) + "\n"


LOOP = re.compile(r"^Loop time of (\S+) on (\d+) procs? for (\d+) steps with (\d+) atoms")
VERSION = re.compile(r"^LIGGGHTS \(Version ([^,)]+)")


def last_thermo_row(lines):
    """THERMO -> value in the last thermo row printed before the last 'Loop time' line (by position:
    LIGGGHTS truncates long names in its thermo header)."""
    loop_at = max(i for i, l in enumerate(lines) if LOOP.match(l))
    for l in reversed(lines[:loop_at]):
        fields = l.split()
        if len(fields) == len(THERMO):
            try:
                return dict(zip(THERMO, map(float, fields)))
            except ValueError:
                return {}  # the header: the run printed no row
    return {}


def main(argv):
    steps, dt, hdr, rows, planes = read_arguments(argv, SCRIPT, "/usr/bin/python3 liggghts_bed.py SNAPSHOT.csv STEPS DT")
    lo, hi, per = hdr["box"]["lo"], hdr["box"]["hi"], [bool(p) for p in hdr["box"]["periodic"]]
    if per != [False, True, False]:
        fail("box periodic %r: this script writes boundary f p f (periodic in y only)" % per)
    for name, _, _, _, velocity in planes:
        if any(v != 0.0 for v in velocity):
            fail("wall %r: moving walls are not supported (velocity %r)" % (name, velocity))
    for n, r in enumerate(rows, start=3):
        if not all(lo[a] <= r[4 + a] <= hi[a] for a in range(3)):
            fail("%s:%d: particle centre %r outside the box" % (argv[1], n, r[4:7]))

    params = contact_parameters(rows)
    skin = 0.25 * min(r[2] for r in rows)
    warm = min(200, steps // 10)
    sys.stderr.write("%s: d50 = %.4g m, m50 = %.4g kg: kn = %.6g N/m, kt = %.6g N/m, gamman = %.6g "
                     "(pairs) %.6g (walls) 1/s, gammat = %.6g %.6g 1/s; skin %.4g m; %d walls\n"
                     % (SCRIPT, params["d50"], params["m50"], params["kn"], params["kt"],
                        params["gamman"][0], params["gamman"][1], params["gammat"][0],
                        params["gammat"][1], skin, len(planes)))

    with tempfile.TemporaryDirectory(prefix="liggghts_bed_") as tmp:
        write_data(os.path.join(tmp, "bed.data"), hdr, rows)
        with open(os.path.join(tmp, "in.bed"), "w") as f:
            f.write(input_script("bed.data", planes, params, skin, dt, warm, steps))
        try:
            run = subprocess.run([BINARY, "-in", "in.bed", "-log", "none", "-echo", "none"], cwd=tmp,
                                 stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        except OSError as e:
            sys.stderr.write("%s: cannot run %s: %s (apt-get install liggghts)\n" % (SCRIPT, BINARY, e))
            sys.exit(1)
    lines = run.stdout.splitlines()
    loops = [LOOP.match(l) for l in lines if LOOP.match(l)]
    if run.returncode != 0 or len(loops) != (2 if warm else 1):
        sys.stderr.write("%s: LIGGGHTS failed (exit %d); its last lines:\n%s\n"
                         % (SCRIPT, run.returncode, "\n".join(lines[-25:])))
        sys.exit(1)
    loop = loops[-1]
    wall, procs, done, atoms = float(loop.group(1)), int(loop.group(2)), int(loop.group(3)), int(loop.group(4))
    if done != steps or atoms != len(rows):
        sys.stderr.write("%s: LIGGGHTS ran %d steps with %d atoms, expected %d with %d\n"
                         % (SCRIPT, done, atoms, steps, len(rows)))
        sys.exit(1)
    thermo = last_thermo_row(lines)
    version = next((m.group(1) for m in map(VERSION.match, lines) if m), "unknown")
    drift = max(abs(thermo.get("c_dz_max", float("nan"))), abs(thermo.get("c_dz_min", float("nan"))))
    pair_contacts = thermo.get("c_contact_sum")
    sys.stderr.write("%s: LIGGGHTS %s, %d proc(s); timed loop %.3f s; thermo at the end %r\n"
                     % (SCRIPT, version, procs, wall, thermo))
    out = dict(particles=len(rows), steps=steps, dt=dt, wall_seconds=wall,
               particle_steps_per_second=len(rows) * steps / wall if wall > 0 else None,
               liggghts_version=version, threads=procs,
               contacts=int(round(pair_contacts / 2)) if pair_contacts is not None else None,
               wall_contacts=int(round(thermo["c_wall_contact_sum"])) if "c_wall_contact_sum" in thermo else None,
               max_z_drift=drift if math.isfinite(drift) else None)
    sys.stdout.write("LIGGGHTS_BENCH " + json.dumps(out) + "\n")
    sys.stdout.flush()


main(sys.argv)
