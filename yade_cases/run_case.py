# Run a fineflow case file in YADE and write the same run folder as `fineflow run`.
#
#   yade -n -x yade_cases/run_case.py CASE.json OUT_DIR [--fineflow BINARY]
#
# The case is validated and put in canonical SI form by the core (`fineflow case CASE.json`;
# binary from --fineflow, else $FINEFLOW_BINARY, else build/release/fineflow beside this
# folder), so both codes read exactly the same input. Writes OUT_DIR/run.json (solver "yade"),
# case.json, snapshots/<stage>.csv (interchange format v1, docs/formats.md) and series.csv.
# Case types: scene, spreading, repose, adhesion (escape and tapoff), with the core's stages;
# every run starts from the world the core exports (`fineflow case CASE --initial-world FILE`).
# Model profiles (model.profile): "paper" and "yade_viscel"; how each part of the model is
# realised, and how exactly, is in yade_cases/README.md.
import json, math, os, socket, subprocess, sys, time, traceback

# under `yade -x`, __file__ is the yade launcher and sys.argv[0] this script
HERE = os.path.dirname(os.path.abspath(sys.argv[0]))
REPO = os.path.dirname(HERE)
COLUMNS = "id,species,radius,mass,x,y,z,vx,vy,vz,wx,wy,wz"
SERIES_COLUMNS = ("time,step,kinetic_translational,kinetic_rotational,gravitational,elastic_normal,"
                  "elastic_shear,elastic_rolling,vdw_potential,dissipated_normal_dashpot,"
                  "dissipated_shear_dashpot,dissipated_sliding,dissipated_rolling,wall_work,balance")
RIGID = 1e9  # yade_viscel walls: modulus and mass this many times the particles' (rigid limit)


class CaseFailure(Exception):
    pass


def utc_now():
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())


def git(*args):
    try:
        return subprocess.run(["git", "-C", REPO] + list(args), capture_output=True, text=True,
                              timeout=20).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ""


class RunRecord:
    """run.json, rewritten atomically at each change (as core/io/provenance.cpp does)."""

    def __init__(self, out_dir, case_file):
        from yade import config, O
        self.file = os.path.join(out_dir, "run.json")
        self.t0 = time.monotonic()
        status = git("status", "--porcelain", "--untracked-files=no")
        self.data = dict(solver="yade", solver_version=str(config.version),
                         code_version=git("describe", "--always", "--dirty", "--tags", "--abbrev=12") or "unknown",  # as cmake/version.cmake
                         commit=git("rev-parse", "HEAD") or "unknown", dirty=bool(status),
                         build_type="yade " + str(config.version) + " (Debian package)",
                         compiler="python " + sys.version.split()[0], host=socket.gethostname(),
                         threads=O.numThreads, case_file=case_file, start=utc_now(),
                         status="running", error=None)
        self.write()

    def write(self):
        partial = self.file + ".partial"
        with open(partial, "w") as f:
            json.dump(self.data, f, indent=2, sort_keys=True)
            f.write("\n")
        os.replace(partial, self.file)

    def finish(self, status, error=None):
        self.data.update(status=status, error=error, end=utc_now(),
                         wall_seconds=time.monotonic() - self.t0)
        self.write()


def canonical_case(case_file, binary, world_file):
    """`fineflow case CASE --initial-world FILE`: the canonical case, its id, dt, and the world
    the core starts it from (docs/case_files.md)."""
    try:
        p = subprocess.run([binary, "case", case_file, "--initial-world", world_file], capture_output=True,
                           text=True, timeout=300)
    except OSError as e:
        raise CaseFailure("cannot run the fineflow binary %r (set --fineflow or FINEFLOW_BINARY): %s"
                          % (binary, e))
    if p.returncode != 0:
        raise CaseFailure((p.stderr.strip() or p.stdout.strip()).replace("fineflow: error: ", ""))
    return json.loads(p.stdout)


# ---------------------------------------------------------------------------------------------
# The paper's model (MODEL.md), mixed as core/model/contact_model.cpp does
def damping_ratio(e):  # Eq. 5
    l = math.log(e)
    return -l / math.sqrt(l * l + math.pi * math.pi)


def mix(a, b):
    return dict(modulus=2 * a["modulus"] * b["modulus"] / (a["modulus"] + b["modulus"]),
                beta=damping_ratio(0.5 * (a["restitution"] + b["restitution"])),
                ratio=0.5 * (a["stiffness_ratio"] + b["stiffness_ratio"]),
                mu=0.5 * (a["friction"] + b["friction"]),
                mu_r=0.5 * (a["rolling_friction"] + b["rolling_friction"]),
                hamaker=math.sqrt(a["hamaker"] * b["hamaker"]), z0=0.5 * (a["z0"] + b["z0"]))


def contact_constants(m, req, kn, mc):
    """Eq. 1-7: kn, eta_n, ks, eta_s (beta_s = beta_n), kr = ks Req^2, Coulomb and rolling limits."""
    ks = kn / m["ratio"]
    return dict(kn=kn, ks=ks, kr=ks * req * req, eta_n=2 * m["beta"] * math.sqrt(mc * kn),
                eta_s=2 * m["beta"] * math.sqrt(mc * ks), mu=m["mu"], roll=m["mu_r"] * req)


def vdw_force(A, req, z0, gap):  # Eq. 8 with the ramp below z0; zero in overlap and beyond Req/4
    if gap <= 0 or gap > 0.25 * req:
        return 0.0
    if gap <= z0:
        return A * req / (6 * z0 * z0) * (gap / z0)
    return A * req / (6 * gap * gap)


def vdw_potential(A, req, z0, gap):
    zmax = 0.25 * req
    if gap >= zmax:
        return 0.0
    well = A * req / (12 * z0) + A * req / 6 * (1 / z0 - 1 / zmax)
    if gap <= 0:
        return -well
    tail = A * req / 6 * (1 / max(gap, z0) - 1 / zmax)
    if gap >= z0:
        return -tail
    return -(tail + A * req / (12 * z0 ** 3) * (z0 * z0 - gap * gap))


# ---------------------------------------------------------------------------------------------
def read_initial_world(info):
    """The world the core starts the case from (`fineflow case --initial-world`): the snapshot's
    box and particles, and the materials, walls' materials, vdW flags and motion beside it."""
    w = info["initial_world"]
    with open(w["file"]) as f:
        header = json.loads(f.readline()[len("# fineflow-snapshot "):])
        columns = f.readline().strip().split(",")
        rows = [dict(zip(columns, line.strip().split(","))) for line in f if line.strip()]
    particles = [dict(id=int(r["id"]), species=int(r["species"]), radius=float(r["radius"]), mass=float(r["mass"]),
                      position=[float(r[k]) for k in "xyz"], velocity=[float(r[k]) for k in ("vx", "vy", "vz")],
                      angular_velocity=[float(r[k]) for k in ("wx", "wy", "wz")]) for r in rows]
    return dict(box=header["box"], particles=particles, species=w["species"], wall_materials=w["wall_materials"],
                walls=[dict(wall) for wall in w["walls"]], gravity=w["gravity"])


def cylinder_segments(radius, smallest_particle_radius, deviation=0.01):
    """Segments of the facet polygon whose faces touch the circle at their middles and whose
    corners lie at most `deviation` x the smallest particle radius outside it."""
    ratio = 1 + deviation * smallest_particle_radius / radius  # 1 / cos(pi / N)
    return max(8, int(math.ceil(math.pi / math.acos(1 / ratio))))


class Scene:
    """A world (from the core's export) built in YADE, with its walls' removal and motion."""

    def __init__(self, info, world):
        import numpy as np
        self.np = np
        c = info["canonical"]
        self.case = c
        self.dt = info["dt"]
        self.profile = c["model"]["profile"]
        self.slots = {k: c["model"][k] != "none" for k in ("normal", "tangential", "rolling", "adhesion")}
        if not self.slots["normal"]:
            raise CaseFailure("$.model.normal: \"none\" is not supported by the YADE runner")
        self.species_material = world["species"]
        self.species = [m["name"] for m in self.species_material]
        self.wall_materials = world["wall_materials"]
        box = world["box"]
        self.lo, self.hi, self.per = box["lo"], box["hi"], [bool(p) for p in box["periodic"]]
        self.gravity = list(world["gravity"])
        self.walls = world["walls"]
        self.particles = world["particles"]
        self.wall_info = {}  # what run.json says about how walls were built (facet cylinders)
        for i, w in enumerate(self.walls):
            if w["adhesion"] and self.slots["adhesion"] and w["type"] != "plane":
                raise CaseFailure("$.walls[%d].adhesion: vdW with a %s wall is not supported by the YADE "
                                  "runner (planes only)" % (i, w["type"]))
            if w["type"] == "plane":
                n = w["normal"]
                axes = [a for a in range(3) if abs(n[a]) > 1e-12]
                if len(axes) != 1:
                    raise CaseFailure("$.walls[%d].normal: the YADE runner needs an axis-aligned plane" % i)
                if self.per[axes[0]]:
                    raise CaseFailure("$.walls[%d].normal: a plane across a periodic axis" % i)

    # geometry ---------------------------------------------------------------------------------
    def layout(self):
        """Cell (periodic runs: all three axes periodic, non-periodic ones with a margin) and shift."""
        rmax = max(p["radius"] for p in self.particles)
        self.rmax = rmax
        self.shift, self.size = [0.0] * 3, [0.0] * 3
        for a in range(3):
            if self.per[a]:
                self.shift[a], self.size[a] = -self.lo[a], self.hi[a] - self.lo[a]
            else:
                lo = min([self.lo[a]] + [p["position"][a] - p["radius"] for p in self.particles])
                hi = max([self.hi[a]] + [p["position"][a] + p["radius"] for p in self.particles])
                margin = max(10 * rmax, 0.5 * (hi - lo))
                self.shift[a], self.size[a] = margin - lo, hi - lo + 2 * margin
        self.periodic = any(self.per)
        if not self.periodic:
            self.shift = [0.0] * 3

    def wall_displacement(self, w, t):
        m = w["motion"]
        start, end = m["start"], m["end"]
        if t <= start:
            return [0.0] * 3
        stop = t if end is None else min(t, end)
        return [v * (stop - start) for v in m["velocity"]]

    def wall_velocity(self, w, t):
        m = w["motion"]
        moving = t >= m["start"] and (m["end"] is None or t < m["end"])
        return list(m["velocity"]) if moving else [0.0] * 3

    def build(self):
        from yade import O, utils, geom
        from yade.wrapper import (ViscElMat, CohFrictMat, ForceResetter, InsertionSortCollider,
                                  Bo1_Sphere_Aabb, Bo1_Box_Aabb, Bo1_Facet_Aabb, InteractionLoop,
                                  NewtonIntegrator, PyRunner)
        import yade.wrapper as W
        self.O = O
        self.layout()
        if self.periodic:
            O.periodic = True
            O.cell.setBox(*self.size)
        paper = self.profile == "paper"
        # one YADE material per fineflow material (walls) and per species (particles)
        def yade_material(m, wall):
            if paper:  # the values that matter are set per contact (Physics.prestep)
                return O.materials.append(CohFrictMat(young=m["modulus"], poisson=1 / m["stiffness_ratio"],
                                                      frictionAngle=math.atan(m["friction"]),
                                                      density=m["density"], isCohesive=False,
                                                      momentRotationLaw=True, fragile=True))
            young = m["modulus"] * (RIGID * max(s["modulus"] for s in self.species_material) / m["modulus"]
                                    if wall else 1.0)
            return O.materials.append(ViscElMat(young=young, poisson=1 / m["stiffness_ratio"],
                                                en=m["restitution"], frictionAngle=math.atan(m["friction"]),
                                                density=m["density"]))
        species_mat = [yade_material(m, False) for m in self.species_material]
        wall_mat = [yade_material(m, True) for m in self.wall_materials]

        self.body_wall = {}    # YADE body id -> wall index
        self.wall_bodies = {}  # wall index -> YADE body ids
        self.body_particle = {}  # YADE body id -> particle index
        extent = 100.0
        heavy = RIGID * max(p["mass"] for p in self.particles)
        rmin = min(p["radius"] for p in self.particles)
        for k, w in enumerate(self.walls):
            if not w["active"]:
                continue
            if w["type"] == "cylinder":
                # an open polygonal tube of facets: faces touch the circle at their middles, the
                # corners lie at most 1% of the smallest particle radius outside it
                n_seg = cylinder_segments(w["radius"], rmin)
                corner = w["radius"] / math.cos(math.pi / n_seg)
                center = [w["center"][a] + self.shift[a] for a in range(3)]
                center[2] += 0.5 * w["height"]
                bodies = geom.facetCylinder(tuple(center), corner, w["height"], segmentsNumber=n_seg, wallMask=4,
                                            fixed=True, material=wall_mat[w["material"]])
                self.wall_info[w["name"]] = dict(facet_segments=n_seg, facets=len(bodies),
                                                 corner_deviation=corner - w["radius"])
            else:
                if w["type"] == "plane":
                    n = w["normal"]
                    a = [i for i in range(3) if abs(n[i]) > 1e-12][0]
                    sign = 1 if n[a] > 0 else -1
                    if self.periodic:
                        half = [extent * self.size[i] if self.per[i] else 0.45 * self.size[i] for i in range(3)]
                        center = [0.5 * self.size[i] for i in range(3)]
                    else:
                        span = max(self.hi[i] - self.lo[i] for i in range(3))
                        half = [10 * span] * 3
                        center = [0.5 * (self.lo[i] + self.hi[i]) for i in range(3)]
                    half[a] = 2 * self.rmax  # a slab whose face on the particles' side is the plane
                    center[a] = w["point"][a] + self.shift[a] - sign * half[a]
                else:
                    half = list(w["half_extents"])
                    center = [w["center"][i] + self.shift[i] for i in range(3)]
                bodies = [utils.box(tuple(center), tuple(half), fixed=True, material=wall_mat[w["material"]])]
            ids = []
            for b in bodies:
                b.state.mass = heavy  # ViscEl solves its dashpot for m1 m2/(m1+m2): a wall is heavy
                i = O.bodies.append(b)
                self.body_wall[i] = k
                ids.append(i)
            self.wall_bodies[k] = ids
        for k, p in enumerate(self.particles):
            pos = tuple(p["position"][a] + self.shift[a] for a in range(3))
            b = utils.sphere(pos, p["radius"], material=species_mat[p["species"]])
            b.state.mass = p["mass"]
            b.state.inertia = (0.4 * p["mass"] * p["radius"] ** 2,) * 3
            b.state.vel, b.state.angVel = tuple(p["velocity"]), tuple(p["angular_velocity"])
            self.body_particle[O.bodies.append(b)] = k
        self.particle_body = {k: i for i, k in self.body_particle.items()}
        self.particle_ids = [self.particle_body[k] for k in range(len(self.particles))]

        sort_axis = self.per.index(False) if False in self.per else 0
        collider = InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Box_Aabb(), Bo1_Facet_Aabb()],
                                         allowBiggerThanPeriod=True, sortAxis=sort_axis, label="collider")
        self.newton = NewtonIntegrator(damping=0.0, gravity=tuple(self.gravity))
        if paper:
            loop = InteractionLoop(
                [W.Ig2_Sphere_Sphere_ScGeom6D(avoidGranularRatcheting=False), W.Ig2_Box_Sphere_ScGeom6D(),
                 W.Ig2_Facet_Sphere_ScGeom6D()],
                [W.Ip2_CohFrictMat_CohFrictMat_CohFrictPhys()],
                [W.Law2_ScGeom6D_CohFrictPhys_CohesionMoment(useIncrementalForm=True, always_use_moment_law=True)])
            self.physics = PaperPhysics(self)
            O.engines = [ForceResetter(), collider,
                         PyRunner(command="_scene.physics.prestep()", iterPeriod=1, initRun=True), loop,
                         PyRunner(command="_scene.physics.poststep()", iterPeriod=1, initRun=True),
                         self.newton]
        else:
            loop = InteractionLoop([W.Ig2_Sphere_Sphere_ScGeom(), W.Ig2_Box_Sphere_ScGeom(),
                                    W.Ig2_Facet_Sphere_ScGeom()],
                                   [W.Ip2_ViscElMat_ViscElMat_ViscElPhys()],
                                   [W.Law2_ScGeom_ViscElPhys_Basic()])
            self.physics = None
            O.engines = [ForceResetter(), collider, loop, self.newton]
        self.refresh_motion()
        O.dt = self.dt

    # changes the case runners make ---------------------------------------------------------------
    def refresh_motion(self):
        self.moving = [(ids, self.walls[k]) for k, ids in self.wall_bodies.items()
                       if self.walls[k]["active"] and any(v != 0 for v in self.walls[k]["motion"]["velocity"])]

    def wall_index(self, name):
        return [w["name"] for w in self.walls].index(name)

    def remove_wall(self, name):
        """An inactive wall exerts nothing: its bodies (and their contacts) are erased."""
        k = self.wall_index(name)
        self.walls[k]["active"] = False
        for i in self.wall_bodies.pop(k, []):
            self.O.bodies.erase(i)
            del self.body_wall[i]
        self.refresh_motion()

    def move_wall(self, name, velocity, start, end):
        """Prescribed motion from `start` to `end` (s); the pose before is kept."""
        w = self.walls[self.wall_index(name)]
        w["motion"] = dict(velocity=list(velocity), start=start, end=end)
        self.refresh_motion()

    def set_gravity(self, g):
        self.gravity = list(g)
        self.newton.gravity = tuple(g)

    def positions(self):
        """Particle centres in case coordinates (unwrapped), one row per particle."""
        np, O = self.np, self.O
        x = np.array([tuple(O.bodies[i].state.pos) for i in self.particle_ids])
        return x - np.array(self.shift)

    def mean_kinetic_energy(self):
        """As the core's settling criterion: translational + rotational, per particle."""
        O = self.O
        e = 0.0
        for i in self.particle_ids:
            st = O.bodies[i].state
            e += 0.5 * st.mass * st.vel.squaredNorm() + 0.5 * st.inertia[0] * st.angVel.squaredNorm()
        return e / len(self.particle_ids)

    def advance(self, limit):
        """Run up to `limit` steps; returns how many ran. Prescribed wall motion: each wall moves
        at its mean velocity over the step, so its poses are exact at every step; between motion
        changes YADE runs uninterrupted (O.run), else step by step (the paper profile's Python
        engines run inside O.step: under O.run, YADE 2023.02a aborts with a GIL error)."""
        O, t, dt = self.O, self.O.time, self.dt
        n = limit
        for ids, w in self.moving:
            d0, d1 = self.wall_displacement(w, t), self.wall_displacement(w, t + dt)
            v = tuple((d1[a] - d0[a]) / dt for a in range(3))
            for i in ids:
                O.bodies[i].state.vel = v
            m = w["motion"]
            for tb in (m["start"], m["end"]):
                if tb is None:
                    continue
                if tb >= t + dt * (1 - 1e-9):  # the velocity is constant until tb
                    n = min(n, max(1, int(math.floor((tb - t) / dt + 1e-9))))
                elif tb > t:
                    n = 1  # this step straddles a change: its mean velocity, once
        if self.physics is not None:
            for _ in range(n):
                O.step()
        else:
            O.run(n, True)
        return n

    # output ------------------------------------------------------------------------------------
    def wrap(self, x, a):
        if not self.per[a]:
            return x
        L = self.hi[a] - self.lo[a]
        y = self.lo[a] + (x - self.lo[a]) % L
        return self.lo[a] if y >= self.hi[a] else y

    def header(self, stage, step):
        t = self.O.time
        walls = []
        for w in self.walls:
            d = self.wall_displacement(w, t)
            j = dict(name=w["name"], type=w["type"])
            if w["type"] == "plane":
                j.update(point=[w["point"][a] + d[a] for a in range(3)], normal=w["normal"])
            elif w["type"] == "box":
                j.update(center=[w["center"][a] + d[a] for a in range(3)], half_extents=w["half_extents"])
            else:
                j.update(center=[w["center"][a] + d[a] for a in range(3)], radius=w["radius"], height=w["height"])
            j.update(velocity=self.wall_velocity(w, t), active=w["active"])
            walls.append(j)
        return dict(format="fineflow-snapshot", version=1, solver="yade", stage=stage, time=t, step=step,
                    box=dict(lo=self.lo, hi=self.hi, periodic=self.per), walls=walls, species=self.species)

    def write_snapshot(self, path, stage, step):
        rows = []
        for k, p in enumerate(self.particles):
            st = self.O.bodies[self.particle_body[k]].state
            x = [self.wrap(st.pos[a] - self.shift[a], a) for a in range(3)]
            rows.append("%d,%d,%s" % (p["id"], p["species"], ",".join(
                "%.17g" % v for v in [p["radius"], st.mass] + x + list(st.vel) + list(st.angVel))))
        partial = path + ".partial"
        with open(partial, "w") as f:
            f.write("# fineflow-snapshot " + json.dumps(self.header(stage, step), separators=(",", ":")) + "\n")
            f.write(COLUMNS + "\n" + "\n".join(rows) + "\n")
        os.replace(partial, path)

    def energies(self):
        """What YADE gives: kinetic, gravitational, elastic (from the springs); the dissipation
        channels are not tallied (NaN)."""
        O = self.O
        kt = kr = grav = 0.0
        for i in self.body_particle:
            st = O.bodies[i].state
            kt += 0.5 * st.mass * st.vel.squaredNorm()
            kr += 0.5 * st.inertia[0] * st.angVel.squaredNorm()
            grav -= st.mass * sum(self.gravity[a] * (st.pos[a] - self.shift[a]) for a in range(3))
        en = es = er = 0.0
        for i in O.interactions:
            ph, g = i.phys, i.geom
            if g.penetrationDepth > 0:
                en += 0.5 * ph.kn * g.penetrationDepth ** 2
            if ph.ks > 0:
                es += 0.5 * ph.shearForce.squaredNorm() / ph.ks
            if self.physics is not None and ph.kr > 0:
                er += 0.5 * ph.moment_bending.squaredNorm() / ph.kr
        vdw = self.physics.vdw_energy() if self.physics is not None else 0.0
        nan = float("nan")
        return [kt, kr, grav, en, es, er, vdw, nan, nan, nan, nan, nan, nan]



class Output:
    """The run folder's stages: a snapshot and a series row each, the list kept in run.json (as
    the core's StageLog), and the steps and compute time of every engine that ran."""

    def __init__(self, out_dir, record):
        self.dir, self.record = out_dir, record
        os.makedirs(os.path.join(out_dir, "snapshots"), exist_ok=True)
        self.series = open(os.path.join(out_dir, "series.csv"), "w")
        self.series.write(SERIES_COLUMNS + "\n")
        self.stages = []
        self.compute = 0.0
        self.steps = 0             # over every engine (escape rounds)
        self.particle_steps = 0.0
        self.last_print = time.monotonic()

    def stage(self, scene, name):
        O = scene.O
        scene.write_snapshot(os.path.join(self.dir, "snapshots", name + ".csv"), name, O.iter)
        self.sample(scene)
        self.stages.append(name)
        self.record.data["stages"] = self.stages
        self.record.write()

    def sample(self, scene):
        O = scene.O
        self.series.write(",".join(["%.17g" % O.time, str(O.iter)] + ["%.17g" % v for v in scene.energies()]) + "\n")
        self.series.flush()

    def run(self, scene, n, label=""):
        """Exactly n steps of the scene (wall motion handled by Scene.advance)."""
        t0 = time.perf_counter()
        done = 0
        while done < n:
            done += scene.advance(n - done)
        dt = time.perf_counter() - t0
        self.compute += dt
        self.steps += n
        self.particle_steps += n * len(scene.particles)
        if time.monotonic() - self.last_print > 5.0:
            self.last_print = time.monotonic()
            sys.stderr.write("[yade %s] step %d, t = %.4g s, %.3g particle-steps/s\n"
                             % (label, scene.O.iter, scene.O.time, self.particle_steps / max(self.compute, 1e-9)))

    def finish(self, scene):
        self.series.close()
        self.record.data.update(steps=self.steps, simulated_time=scene.O.time, compute_seconds=self.compute,
                                stages=self.stages,
                                particle_steps_per_second=self.particle_steps / self.compute if self.compute > 0 else 0.0)


def run_scene(scene, out, record):
    c = scene.case
    O = scene.O
    total = int(math.ceil(c["duration"] / scene.dt - 1e-9))
    interval = c["output"]["interval"]
    every = max(1, int(round(interval / scene.dt))) if interval > 0 else total
    record.data.update(total_steps=total)
    index, step = 0, 0
    out.stage(scene, "t%04d" % index)
    index += 1
    while step < total:
        target = min(total, (step // every + 1) * every)
        out.run(scene, target - step, "scene")
        step = target
        if step % every == 0 and step != total:
            out.stage(scene, "t%04d" % index)
            index += 1
    out.stage(scene, "final")


def settle(scene, out, record, deposition, phase, check_every=200):
    """The core's settle_phase: until the mean kinetic energy per particle is below
    deposition.ke_threshold, checked every 200 steps once deposition.min_time has passed, or
    until deposition.max_time; the outcome goes to run.json under deposition.<phase>."""
    O = scene.O
    t0, s0 = O.time, O.iter
    while True:
        k = O.iter - s0
        if k > 0 and k % check_every == 0:
            ke = scene.mean_kinetic_energy()
            elapsed = O.time - t0
            if (ke < deposition["ke_threshold"] and elapsed >= deposition["min_time"]) or elapsed >= deposition["max_time"]:
                settled = ke < deposition["ke_threshold"] and elapsed >= deposition["min_time"]
                record.data.setdefault("deposition", {})[phase] = dict(
                    settled=settled, mean_kinetic_energy=ke, threshold=deposition["ke_threshold"],
                    time=O.time - t0, steps=k)
                record.write()
                if not settled:
                    sys.stderr.write("run_case.py: warning: %s did not settle: mean kinetic energy %.3g J per particle "
                                     "is above deposition.ke_threshold %.3g J after deposition.max_time %.3g s; "
                                     "recorded as settled: false\n" % (phase, ke, deposition["ke_threshold"],
                                                                        deposition["max_time"]))
                return settled
        out.run(scene, check_every - k % check_every, phase)


def run_spreading(scene, out, record, info):
    """core/cases/spreading.cpp: inserted, settled (deposited), the front wall and the gap
    closure removed, the blade moving at V with stages every stage_spacing of travel, until no
    particle is ahead of the blade within ahead_window or at the maximum travel."""
    c = scene.case
    O = scene.O
    np = scene.np
    sp, blade = c["spreading"], c["blade"]
    record.data["fine_particles"] = sum(1 for p in scene.particles if p["species"] == 1)
    out.stage(scene, "inserted")
    settle(scene, out, record, c["deposition"], "pile")
    out.stage(scene, "deposited")
    if sp["stop_after_deposition"]:
        record.data["end_reason"] = "stop after deposition"
        return
    V = blade["speed"]
    scene.remove_wall("front_wall")
    scene.remove_wall("gap_closure")
    scene.move_wall("blade", [V, 0.0, 0.0], O.time, O.time + sp["max_travel"] / V)
    t_start, s0 = O.time, O.iter
    total = int(math.ceil(sp["max_travel"] / V / scene.dt))
    check_every, next_stage = 100, 1
    radius = np.array([p["radius"] for p in scene.particles])
    end_reason = "maximum travel"
    while True:
        s = O.iter - s0
        if s > 0 and (s % check_every == 0 or s >= total):
            travel = V * (O.time - t_start)
            while next_stage <= sp["stages"] and travel >= next_stage * sp["stage_spacing"]:
                out.stage(scene, "blade_%d" % next_stage)
                next_stage += 1
            x = scene.positions()[:, 0]
            if not np.any((x > travel) & (x - radius < travel + sp["ahead_window"])):
                end_reason = "no particle ahead of the blade"
                break
            if s >= total:
                break
        out.run(scene, min(check_every - s % check_every, total - s) if s < total else 1, "spreading")
    travel = V * (O.time - t_start)
    record.data.update(end_reason=end_reason, blade_travel=travel)
    out.stage(scene, "final")
    sys.stderr.write("spreading: ended (%s) at blade travel %.4g m\n" % (end_reason, travel))


def run_repose(scene, out, record, info):
    """core/cases/repose.cpp: inserted, settled in the cylinder (filled), the cylinder lifted at
    lift_speed until its bottom edge is one largest diameter above the column (lifted), removed,
    the heap settled (final)."""
    c = scene.case
    O = scene.O
    out.stage(scene, "inserted")
    settle(scene, out, record, c["deposition"], "fill")
    out.stage(scene, "filled")
    radius = scene.np.array([p["radius"] for p in scene.particles])
    top = max(0.0, float(scene.np.max(scene.positions()[:, 2] + radius)))
    lift = top + info["powder"]["d_max"]
    speed = c["cylinder"]["lift_speed"]
    scene.move_wall("cylinder", [0.0, 0.0, speed], O.time, O.time + lift / speed)
    record.data["lift_distance"] = lift
    out.run(scene, int(math.ceil(lift / speed / scene.dt)), "lift")
    out.stage(scene, "lifted")
    scene.remove_wall("cylinder")
    settle(scene, out, record, c["deposition"], "heap")
    out.stage(scene, "final")


def run_tapoff(scene, out, record, info):
    """core/cases/adhesion.cpp (tap-off): the layer settles on the plate (settled); gravity off,
    the plate moves away at tap_speed for tap_time (final)."""
    c = scene.case
    O = scene.O
    settle(scene, out, record, c["deposition"], "layer")
    out.stage(scene, "settled")
    scene.set_gravity([0.0, 0.0, 0.0])
    t = c["tapoff"]
    scene.move_wall("bed", [0.0, 0.0, -t["tap_speed"]], O.time, O.time + t["tap_time"])
    out.run(scene, int(math.ceil(t["tap_time"] / scene.dt)), "tap")
    out.stage(scene, "final")


def escape_round(scene, out, escape_time):
    """core/cases/adhesion.cpp run_escape_round: after every step, a particle beyond the vdW
    range (Req/4 = r/4 for the bed) moving away has escaped (+1), one moving back has adhered
    (-1); until all are decided or escape.time has passed."""
    O = scene.O
    n = len(scene.particles)
    outcome = [0] * n
    decided = 0
    limit = int(math.ceil(escape_time / scene.dt))
    radius = [p["radius"] for p in scene.particles]
    ids = [p["id"] for p in scene.particles]
    s = 0
    while s < limit and decided < n:
        out.run(scene, 1, "escape")
        s += 1
        for k in range(n):
            if outcome[ids[k]] != 0:
                continue
            st = O.bodies[scene.particle_ids[k]].state
            gap = st.pos[2] - scene.shift[2] - radius[k]
            if gap > 0.25 * radius[k] and st.vel[2] > 0:
                outcome[ids[k]] = 1
                decided += 1
            elif st.vel[2] < 0:
                outcome[ids[k]] = -1
                decided += 1
    return outcome


def run_escape(info, case_file, binary, out, record, work_dir):
    """core/cases/adhesion.cpp run_escape: rounds of radii, each a new world (the core's
    escape_world for those radii, exported by `fineflow case` from the case file with
    escape.radii replaced, so positions, launch speeds and dt are the core's), refined between
    the largest adhering and the smallest escaping radius."""
    from yade import O
    c = info["canonical"]
    e = c["escape"]
    with open(case_file) as f:
        user_case = json.load(f)
    listed = user_case.get("escape", {}).get("radii")
    radii = sorted(c["escape"]["radii"])
    rounds, lo, hi = [], 0.0, 0.0
    scene = None
    for k in range(e["refine_rounds"] + 1):
        variant = json.loads(json.dumps(user_case))
        if k == 0 and listed is not None:
            # the listed radii as given (units, digits), in ascending order as the core runs them
            order = sorted(range(len(listed)), key=lambda i: c["escape"]["radii"][i])
            variant["escape"]["radii"] = [listed[i] for i in order]
        elif k > 0:
            variant.setdefault("escape", {})["radii"] = radii
        round_file = os.path.join(work_dir, "escape_round_%d.json" % k)
        with open(round_file, "w") as f:
            json.dump(variant, f)
        round_info = canonical_case(round_file, binary, os.path.join(work_dir, "escape_round_%d.csv" % k))
        if k > 0:
            O.reset()
        scene = Scene(round_info, read_initial_world(round_info))
        globals()["_scene"] = scene
        import builtins
        builtins._scene = scene
        scene.build()
        if k == 0:
            record.data.update(dt=scene.dt, dt_critical=round_info["dt_critical"], particles=len(scene.particles))
        radii = [p["radius"] for p in scene.particles]
        outcome = escape_round(scene, out, e["time"])
        rounds.append([dict(radius=r, outcome="escaped" if o > 0 else "adhered" if o < 0 else "undecided")
                       for r, o in zip(radii, outcome)])
        out.stage(scene, "round_%d" % k)
        for r, o in zip(radii, outcome):
            if o < 0:
                lo = max(lo, r)
            if o > 0:
                hi = r if hi == 0.0 else min(hi, r)
        record.data["escape"] = dict(rounds=rounds, bracket=[lo, hi])
        record.write()
        if not (lo > 0.0 and hi > lo):
            sys.stderr.write("escape test: no bracket after round %d (all radii %s); refinement stops\n"
                             % (k, "adhered" if lo > 0.0 else "escaped"))
            break
        if k == e["refine_rounds"]:
            break
        m = e["radii_per_round"]
        radii = [lo + (hi - lo) * i / (m + 1) for i in range(1, m + 1)]
    out.stage(scene, "final")
    return scene


class PaperPhysics:
    """The paper profile's additions to CohFrict: per-contact constants before the law sees a
    new contact; the normal and shear dashpots and the vdW force after it."""

    def __init__(self, scene):
        np = scene.np
        self.s = scene
        self.np = np
        n = len(scene.particles)
        self.radius = np.array([p["radius"] for p in scene.particles])
        self.mass = np.array([p["mass"] for p in scene.particles])
        self.spec = [p["species"] for p in scene.particles]
        mats = scene.species_material
        self.pair_mix = [[mix(a, b) for b in mats] for a in mats]
        self.wall_mix = [[mix(a, w) for w in scene.wall_materials] for a in mats]
        self.vdw = scene.slots["adhesion"]
        self.rolling = scene.slots["rolling"]
        self.tangential = scene.slots["tangential"]
        self.cache = {}  # (id1, id2) -> contact constants
        self.collider_runs = -1
        self.ended = []   # contacts that ended this step (re-armed by prestep)
        self.live = set()
        if self.vdw:
            sp = np.array(self.spec)
            A = np.array([[m["hamaker"] for m in row] for row in self.pair_mix])
            Z = np.array([[m["z0"] for m in row] for row in self.pair_mix])
            iu, ju = np.triu_indices(n, 1)
            self.iu, self.ju = iu, ju
            r = self.radius
            self.sum_r = r[iu] + r[ju]
            self.req = r[iu] * r[ju] / (r[iu] + r[ju])
            self.A = A[sp[iu], sp[ju]]
            self.z0 = Z[sp[iu], sp[ju]]
            self.bodies = np.array([scene.particle_body[k] for k in range(n)])
            self.period = np.array([scene.hi[a] - scene.lo[a] if scene.per[a] else 0.0 for a in range(3)])
            self.adhesive_planes = []
            for k, w in enumerate(scene.walls):
                if w["type"] == "plane" and w["adhesion"]:
                    self.adhesive_planes.append((k, np.array([self.wall_mix[s][w["material"]]["hamaker"] for s in self.spec]),
                                                 np.array([self.wall_mix[s][w["material"]]["z0"] for s in self.spec])))

    def constants(self, id1, id2):
        s = self.s
        if id1 in s.body_wall or id2 in s.body_wall:
            wall, part = (id1, id2) if id1 in s.body_wall else (id2, id1)
            k = s.body_particle[part]
            m = self.wall_mix[self.spec[k]][s.walls[s.body_wall[wall]]["material"]]
            r, mass = self.radius[k], self.mass[k]
            return contact_constants(m, r, 4 * m["modulus"] * r, mass)  # kn = 4 Ec R [MODEL.md choice]
        a, b = s.body_particle[id1], s.body_particle[id2]
        m = self.pair_mix[self.spec[a]][self.spec[b]]
        ra, rb, ma, mb = self.radius[a], self.radius[b], self.mass[a], self.mass[b]
        return contact_constants(m, ra * rb / (ra + rb), 2 * m["modulus"] * (ra + rb), ma * mb / (ma + mb))

    def prestep(self):
        """Give every interaction the collider proposes its physics before the InteractionLoop
        makes it real, so the law uses MODEL.md's kn, ks, kr and limits from its first step (the
        Ip2 functor leaves an existing phys alone). New candidates appear only when the collider
        has run; an ended contact loses its phys and stays a candidate: both are re-armed."""
        O = self.s.O
        runs = O.engines[1].numAction
        if runs != self.collider_runs:
            self.collider_runs = runs
            candidates = O.interactions.all(False)
        else:
            candidates = [O.interactions[a, b] for a, b in self.ended if O.interactions.has(a, b)]
        self.ended = []
        walls = self.s.body_wall
        for i in candidates:
            if i.id1 in walls and i.id2 in walls:
                continue  # touching walls (the blade and the gap closure): never a contact
            if not i.isReal and i.phys is None:
                i.phys = self.physics_of(i.id1, i.id2)

    def physics_of(self, id1, id2):
        from yade.wrapper import CohFrictPhys
        c = self.constants(id1, id2)
        self.cache[(id1, id2)] = c
        return CohFrictPhys(kn=c["kn"], ks=c["ks"] if self.tangential else 0.0,
                            kr=c["kr"] if self.rolling else 0.0, ktw=0.0,
                            tangensOfFrictionAngle=c["mu"] if self.tangential else 0.0,
                            maxRollPl=c["roll"] if self.rolling else 0.0, maxTwistPl=0.0,
                            momentRotationLaw=self.rolling, fragile=True)

    def poststep(self):
        from yade import Vector3
        O = self.s.O
        dt = self.s.dt
        cell = self.s.size
        live = set()
        for i in O.interactions:
            live.add((i.id1, i.id2))
            c = self.cache.get((i.id1, i.id2))
            if c is None:
                c = self.cache[(i.id1, i.id2)] = self.constants(i.id1, i.id2)
            g, ph = i.geom, i.phys
            b1, b2 = O.bodies[i.id1].state, O.bodies[i.id2].state
            n = g.normal
            if g.penetrationDepth <= 0:
                continue  # the law has just ended this contact
            shift = Vector3(*(i.cellDist[a] * cell[a] for a in range(3))) if self.s.periodic else None
            rate = -(b2.vel - b1.vel).dot(n)  # the lever terms have no normal part
            f = n * (c["eta_n"] * rate)
            if self.tangential:
                elastic = ph.kn * g.penetrationDepth
                sliding = ph.shearForce.norm() >= ph.tangensOfFrictionAngle * elastic * (1 - 1e-12)
                if not sliding:  # PFC convention: the shear dashpot acts only while sticking
                    f = f - g.shearInc * (c["eta_s"] / dt)
            O.forces.addF(i.id1, -f)
            O.forces.addF(i.id2, f)
            cp = g.contactPoint
            p2 = b2.pos + shift if shift is not None else b2.pos
            O.forces.addT(i.id1, (cp - b1.pos).cross(-f))
            O.forces.addT(i.id2, (cp - p2).cross(f))
        self.ended = list(self.live - live)
        self.live = live
        if self.vdw:
            self.apply_vdw()

    def positions(self):
        np = self.np
        return np.array([tuple(self.s.O.bodies[int(b)].state.pos) for b in self.bodies])

    def pair_gaps(self, x):
        np = self.np
        d = x[self.ju] - x[self.iu]
        for a in range(3):
            if self.period[a] > 0:
                d[:, a] -= self.period[a] * np.round(d[:, a] / self.period[a])
        dist = np.sqrt((d * d).sum(axis=1))
        return d, dist, dist - self.sum_r

    def plane_gaps(self, x, k):
        np = self.np
        w = self.s.walls[k]
        disp = self.s.wall_displacement(w, self.s.O.time)
        point = np.array([w["point"][a] + disp[a] + self.s.shift[a] for a in range(3)])
        normal = np.array(w["normal"], dtype=float)
        normal /= np.linalg.norm(normal)
        return normal, (x - point) @ normal - self.radius

    def apply_vdw(self):
        from yade import Vector3
        np = self.np
        O = self.s.O
        x = self.positions()
        d, dist, gap = self.pair_gaps(x)
        for q in np.nonzero((gap > 0) & (gap <= 0.25 * self.req))[0]:
            F = vdw_force(self.A[q], self.req[q], self.z0[q], gap[q])
            f = Vector3(*(d[q] / dist[q] * F))  # attraction: on i towards j, on j towards i
            O.forces.addF(int(self.bodies[self.iu[q]]), f)
            O.forces.addF(int(self.bodies[self.ju[q]]), -f)
        for k, A, Z in self.adhesive_planes:
            if not self.s.walls[k]["active"]:
                continue
            normal, gap = self.plane_gaps(x, k)
            for p in np.nonzero((gap > 0) & (gap <= 0.25 * self.radius))[0]:
                F = vdw_force(A[p], self.radius[p], Z[p], gap[p])
                O.forces.addF(int(self.bodies[p]), Vector3(*(-normal * F)))

    def vdw_energy(self):
        if not self.vdw:
            return 0.0
        x = self.positions()
        _, _, gap = self.pair_gaps(x)
        e = sum(vdw_potential(self.A[q], self.req[q], self.z0[q], gap[q]) for q in range(len(gap))
                if gap[q] < 0.25 * self.req[q])
        for k, A, Z in self.adhesive_planes:
            if not self.s.walls[k]["active"]:
                continue
            _, g = self.plane_gaps(x, k)
            e += sum(vdw_potential(A[p], self.radius[p], Z[p], g[p]) for p in range(len(g))
                     if g[p] < 0.25 * self.radius[p])
        return e


def main(argv):
    args = [a for a in argv[1:]]
    binary = os.environ.get("FINEFLOW_BINARY", os.path.join(REPO, "build", "release", "fineflow"))
    if "--fineflow" in args:
        k = args.index("--fineflow")
        if k + 1 >= len(args):
            sys.stderr.write("run_case.py: --fineflow needs a path\n")
            return 2
        binary = args[k + 1]
        del args[k:k + 2]
    if len(args) != 2:
        sys.stderr.write("usage: yade -n -x yade_cases/run_case.py CASE.json OUT_DIR [--fineflow BINARY]\n")
        return 2
    case_file, out_dir = args
    os.makedirs(out_dir, exist_ok=True)
    record = RunRecord(out_dir, case_file)
    import tempfile
    work_dir = tempfile.mkdtemp(prefix="run_case_")
    try:
        info = canonical_case(case_file, binary, os.path.join(work_dir, "initial_world.csv"))
        c = info["canonical"]
        case_type = info["case_type"]
        mode = c.get("mode") if case_type == "adhesion" else None
        record.data.update(case_id=info["case_id"], case_type=case_type, seed=c.get("seed", 0),
                           model_profile=c["model"]["profile"], dt=info["dt"], dt_critical=info.get("dt_critical"))
        with open(os.path.join(out_dir, "case.json"), "w") as f:
            json.dump(c, f, indent=2, sort_keys=True)
            f.write("\n")
        record.write()
        out = Output(out_dir, record)
        if mode == "escape":
            scene = run_escape(info, case_file, binary, out, record, work_dir)
        else:
            scene = Scene(info, read_initial_world(info))
            globals()["_scene"] = scene
            import builtins
            builtins._scene = scene  # PyRunner commands run in YADE's __main__ namespace
            scene.build()
            record.data.update(particles=len(scene.particles), walls_built=scene.wall_info)
            record.write()
            sys.stderr.write("run_case.py: %s case %s in YADE: %d particles, dt = %.3g s, profile %s\n"
                             % (case_type, info["case_id"], len(scene.particles), scene.dt, scene.profile))
            runner = dict(scene=lambda: run_scene(scene, out, record),
                          spreading=lambda: run_spreading(scene, out, record, info),
                          repose=lambda: run_repose(scene, out, record, info),
                          adhesion=lambda: run_tapoff(scene, out, record, info))[case_type]
            runner()
        out.finish(scene)
        if c["output"]["vtk"]:
            # ParaView files from the snapshots, by the core's own writer (as `fineflow run` writes them)
            record.write()
            p = subprocess.run([binary, "vtk", out_dir], capture_output=True, text=True)
            if p.returncode != 0:
                raise CaseFailure("fineflow vtk %s: %s" % (out_dir, (p.stderr or p.stdout).strip()))
        record.finish("completed")
        sys.stdout.write("run_case.py: %s case %s completed in YADE: %d steps, %.4g particle-steps/s, stages %s, "
                         "run record %s\n" % (case_type, info["case_id"], record.data["steps"],
                                              record.data["particle_steps_per_second"], " ".join(out.stages),
                                              record.file))
        return 0
    except CaseFailure as e:
        record.finish("failed", str(e))
        sys.stderr.write("run_case.py: error: %s\n" % e)
        return 2
    except Exception as e:  # a failed run never looks complete
        record.finish("failed", "%s: %s" % (type(e).__name__, e))
        traceback.print_exc()
        return 2
    finally:
        import shutil
        shutil.rmtree(work_dir, ignore_errors=True)


if __name__ == "__main__":
    code = main(sys.argv)
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)  # YADE's interpreter would otherwise stay alive
