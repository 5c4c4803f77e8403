# Run a fineflow case file in YADE and write the same run folder as `fineflow run`.
#
#   yade -n -x yade_cases/run_case.py CASE.json OUT_DIR [--fineflow BINARY]
#
# The case is validated and put in canonical SI form by the core (`fineflow case CASE.json`;
# binary from --fineflow, else $FINEFLOW_BINARY, else build/release/fineflow beside this
# folder), so both codes read exactly the same input. Writes OUT_DIR/run.json (solver "yade"),
# case.json, snapshots/<stage>.csv (interchange format v1, docs/formats.md) and series.csv.
# Case types: scene. Model profiles (model.profile): "paper" and "yade_viscel"; how each part of
# the model is realised, and how exactly, is in yade_cases/README.md.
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
                         code_version=git("describe", "--always", "--dirty", "--tags") or "unknown",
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


def canonical_case(case_file, binary):
    try:
        p = subprocess.run([binary, "case", case_file], capture_output=True, text=True, timeout=120)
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
class Scene:
    """The canonical scene case built in YADE."""

    def __init__(self, info):
        import numpy as np
        self.np = np
        c = info["canonical"]
        self.case = c
        self.dt = info["dt"]
        self.profile = c["model"]["profile"]
        self.slots = {k: c["model"][k] != "none" for k in ("normal", "tangential", "rolling", "adhesion")}
        if not self.slots["normal"]:
            raise CaseFailure("$.model.normal: \"none\" is not supported by the YADE runner")
        self.materials = c["materials"]
        self.species = [s["name"] for s in c["species"]]
        self.species_material = [self.materials[s["material"]] for s in c["species"]]
        self.material_names = sorted(self.materials)  # walls index materials by sorted name
        dom = c["domain"]
        self.lo, self.hi, self.per = dom["lo"], dom["hi"], [bool(p) for p in dom["periodic"]]
        self.gravity = c["gravity"]
        self.duration = c["duration"]
        self.interval = c["output"]["interval"]
        self.walls = c.get("walls", [])
        self.particles = c["particles"]
        for i, w in enumerate(self.walls):
            if w["type"] == "cylinder":
                raise CaseFailure("$.walls[%d].type: \"cylinder\" is not supported by the YADE runner yet" % i)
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
        stop = t if end < 0 else min(t, end)
        return [v * (stop - start) for v in m["velocity"]]

    def wall_velocity(self, w, t):
        m = w["motion"]
        moving = t >= m["start"] and (m["end"] < 0 or t < m["end"])
        return list(m["velocity"]) if moving else [0.0] * 3

    def build(self):
        from yade import O, utils
        from yade.wrapper import (ViscElMat, CohFrictMat, ForceResetter, InsertionSortCollider,
                                  Bo1_Sphere_Aabb, Bo1_Box_Aabb, InteractionLoop, NewtonIntegrator,
                                  PyRunner)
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
        wall_mat = {name: yade_material(self.materials[name], True) for name in self.material_names}

        self.body_wall = {}    # YADE body id -> wall index
        self.body_particle = {}  # YADE body id -> particle index
        extent = 100.0
        heavy = RIGID * max(4 / 3 * math.pi * p["radius"] ** 3 * self.species_material[self.species.index(p["species"])]["density"]
                            for p in self.particles)
        for k, w in enumerate(self.walls):
            if not w["active"]:
                continue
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
            b = utils.box(tuple(center), tuple(half), fixed=True, material=wall_mat[w["material"]])
            b.state.mass = heavy  # ViscEl solves its dashpot for m1 m2/(m1+m2): a wall is heavy
            self.body_wall[O.bodies.append(b)] = k
        for k, p in enumerate(self.particles):
            s = self.species.index(p["species"])
            pos = tuple(p["position"][a] + self.shift[a] for a in range(3))
            b = utils.sphere(pos, p["radius"], material=species_mat[s])
            mass = 4 / 3 * math.pi * p["radius"] ** 3 * p["density"]
            b.state.mass = mass
            b.state.inertia = (0.4 * mass * p["radius"] ** 2,) * 3
            b.state.vel, b.state.angVel = tuple(p["velocity"]), tuple(p["angular_velocity"])
            self.body_particle[O.bodies.append(b)] = k
        self.particle_body = {k: i for i, k in self.body_particle.items()}

        sort_axis = self.per.index(False) if False in self.per else 0
        collider = InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Box_Aabb()], allowBiggerThanPeriod=True,
                                         sortAxis=sort_axis, label="collider")
        if paper:
            loop = InteractionLoop(
                [W.Ig2_Sphere_Sphere_ScGeom6D(avoidGranularRatcheting=False), W.Ig2_Box_Sphere_ScGeom6D()],
                [W.Ip2_CohFrictMat_CohFrictMat_CohFrictPhys()],
                [W.Law2_ScGeom6D_CohFrictPhys_CohesionMoment(useIncrementalForm=True, always_use_moment_law=True)])
            self.physics = PaperPhysics(self)
            O.engines = [ForceResetter(), collider,
                         PyRunner(command="_scene.physics.prestep()", iterPeriod=1, initRun=True), loop,
                         PyRunner(command="_scene.physics.poststep()", iterPeriod=1, initRun=True),
                         NewtonIntegrator(damping=0.0, gravity=tuple(self.gravity))]
        else:
            loop = InteractionLoop([W.Ig2_Sphere_Sphere_ScGeom(), W.Ig2_Box_Sphere_ScGeom()],
                                   [W.Ip2_ViscElMat_ViscElMat_ViscElPhys()],
                                   [W.Law2_ScGeom_ViscElPhys_Basic()])
            self.physics = None
            O.engines = [ForceResetter(), collider, loop,
                         NewtonIntegrator(damping=0.0, gravity=tuple(self.gravity))]
        self.moving = [(i, self.walls[k]) for i, k in self.body_wall.items()
                       if any(v != 0 for v in self.walls[k]["motion"]["velocity"])]
        O.dt = self.dt

    def advance(self, limit):
        """Run up to `limit` steps; returns how many ran. Prescribed wall motion: each wall moves
        at its mean velocity over the step, so its poses are exact at every step; between motion
        changes YADE runs uninterrupted (O.run), else step by step (the paper profile's Python
        engines run inside O.step: under O.run, YADE 2023.02a aborts with a GIL error)."""
        O, t, dt = self.O, self.O.time, self.dt
        n = limit
        for i, w in self.moving:
            d0, d1 = self.wall_displacement(w, t), self.wall_displacement(w, t + dt)
            O.bodies[i].state.vel = tuple((d1[a] - d0[a]) / dt for a in range(3))
            m = w["motion"]
            for tb in (m["start"], m["end"]):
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
            else:
                j.update(center=[w["center"][a] + d[a] for a in range(3)], half_extents=w["half_extents"])
            j.update(velocity=self.wall_velocity(w, t), active=w["active"])
            walls.append(j)
        return dict(format="fineflow-snapshot", version=1, solver="yade", stage=stage, time=t, step=step,
                    box=dict(lo=self.lo, hi=self.hi, periodic=self.per), walls=walls, species=self.species)

    def write_snapshot(self, path, stage, step):
        rows = []
        for k, p in enumerate(self.particles):
            st = self.O.bodies[self.particle_body[k]].state
            x = [self.wrap(st.pos[a] - self.shift[a], a) for a in range(3)]
            rows.append("%d,%d,%s" % (k, self.species.index(p["species"]), ",".join(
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

    def run(self, out_dir, record):
        O = self.O
        total = int(math.ceil(self.duration / self.dt - 1e-9))
        every = max(1, int(round(self.interval / self.dt))) if self.interval > 0 else total
        record.data.update(dt=self.dt, particles=len(self.particles), total_steps=total)
        record.write()
        os.makedirs(os.path.join(out_dir, "snapshots"), exist_ok=True)
        series = open(os.path.join(out_dir, "series.csv"), "w")
        series.write(SERIES_COLUMNS + "\n")

        def sample(step):
            series.write(",".join(["%.17g" % O.time, str(step)] + ["%.17g" % v for v in self.energies()]) + "\n")
            series.flush()

        stages = []
        def stage(name, step):
            stages.append(name)
            self.write_snapshot(os.path.join(out_dir, "snapshots", name + ".csv"), name, step)

        index, step = 0, 0
        stage("t%04d" % index, 0)
        index += 1
        sample(0)
        compute = 0.0
        last_print = time.monotonic()
        while step < total:
            target = min(total, (step // every + 1) * every)
            t0 = time.perf_counter()
            while step < target:
                n = self.advance(target - step)
                step += n
            compute += time.perf_counter() - t0
            if step % every == 0 and step != total:
                stage("t%04d" % index, step)
                index += 1
                sample(step)
            if time.monotonic() - last_print > 2.0 or step == total:
                last_print = time.monotonic()
                sys.stderr.write("[yade scene] step %d/%d (%.1f%%) t=%.4g s  %.3g particle-steps/s\n"
                                 % (step, total, 100.0 * step / total, O.time,
                                    len(self.particles) * step / compute if compute > 0 else 0))
        sample(step)
        stage("final", step)
        series.close()
        record.data.update(steps=total, simulated_time=O.time, compute_seconds=compute, stages=stages,
                           particle_steps_per_second=len(self.particles) * total / compute if compute > 0 else 0.0)


class PaperPhysics:
    """The paper profile's additions to CohFrict: per-contact constants before the law sees a
    new contact; the normal and shear dashpots and the vdW force after it."""

    def __init__(self, scene):
        np = scene.np
        self.s = scene
        self.np = np
        n = len(scene.particles)
        self.radius = np.array([p["radius"] for p in scene.particles])
        self.mass = np.array([4 / 3 * math.pi * p["radius"] ** 3 * p["density"] for p in scene.particles])
        self.spec = [scene.species.index(p["species"]) for p in scene.particles]
        mats = scene.species_material
        self.pair_mix = [[mix(a, b) for b in mats] for a in mats]
        self.wall_mix = [{name: mix(a, scene.materials[name]) for name in scene.material_names} for a in mats]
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
                if w["type"] == "plane" and w["adhesion"] and w["active"]:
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
        for i in candidates:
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
    try:
        info = canonical_case(case_file, binary)
        c = info["canonical"]
        record.data.update(case_id=info["case_id"], case_type=info["case_type"], seed=c.get("seed", 0),
                           model_profile=c["model"]["profile"], dt_critical=info.get("dt_critical"))
        with open(os.path.join(out_dir, "case.json"), "w") as f:
            json.dump(c, f, indent=2, sort_keys=True)
            f.write("\n")
        record.write()
        if info["case_type"] != "scene":
            raise CaseFailure("$.case_type: \"%s\" is not supported by the YADE runner yet (scene only)"
                              % info["case_type"])
        scene = Scene(info)
        globals()["_scene"] = scene
        import builtins
        builtins._scene = scene  # PyRunner commands run in YADE's __main__ namespace
        scene.build()
        scene.run(out_dir, record)
        record.finish("completed")
        sys.stdout.write("run_case.py: %s case %s completed in YADE: %d steps, %.4g particle-steps/s, run "
                         "record %s\n" % (info["case_type"], info["case_id"], record.data["steps"],
                                          record.data["particle_steps_per_second"], record.file))
        return 0
    except CaseFailure as e:
        record.finish("failed", str(e))
        sys.stderr.write("run_case.py: error: %s\n" % e)
        return 2
    except Exception as e:  # a failed run never looks complete
        record.finish("failed", "%s: %s" % (type(e).__name__, e))
        traceback.print_exc()
        return 2


if __name__ == "__main__":
    code = main(sys.argv)
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)  # YADE's interpreter would otherwise stay alive
