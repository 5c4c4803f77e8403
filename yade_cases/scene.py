"""A world exported by the core, built in YADE: walls, particles and engines of the model profile,
the walls' removal and prescribed motion, stepping, and the state a snapshot records."""
import math

import numpy as np

from .export import CaseFailure

RIGID = 1e9  # yade_viscel walls: modulus and mass this many times the particles' (rigid limit)


def cylinder_segments(radius, smallest_particle_radius, deviation=0.01):
    """Segments of the facet polygon whose faces touch the circle at their middles and whose
    corners lie at most `deviation` x the smallest particle radius outside it."""
    ratio = 1 + deviation * smallest_particle_radius / radius  # 1 / cos(pi / N)
    return max(8, int(math.ceil(math.pi / math.acos(1 / ratio))))


class Scene:
    """A world (from the core's export) built in YADE, with its walls' removal and motion."""

    def __init__(self, info, world, coefficients=None):
        c = info["canonical"]
        self.case = c
        self.dt = info["dt"]
        self.profile = c["model"]["profile"]
        self.enabled = {k: c["model"][k] != "none" for k in ("normal", "tangential", "rolling", "adhesion")}
        if not self.enabled["normal"]:
            raise CaseFailure("$.model.normal: \"none\" is not supported by the YADE runner")
        self.species_material = world["species"]
        self.species = [m["name"] for m in self.species_material]
        self.wall_materials = world["wall_materials"]
        box = world["box"]
        self.lo, self.hi, self.per = box["lo"], box["hi"], [bool(p) for p in box["periodic"]]
        self.gravity = list(world["gravity"])
        self.walls = world["walls"]
        self.particles = world["particles"]
        self.coefficients = coefficients  # (pairs, walls) of the core's export: the paper profile
        self.wall_info = {}  # what run.json says about how walls were built (facet cylinders)
        for i, w in enumerate(self.walls):
            if w["adhesion"] and self.enabled["adhesion"] and w["type"] != "plane":
                raise CaseFailure("$.walls[%d].adhesion: vdW with a %s wall is not supported by the YADE "
                                  "runner (planes only)" % (i, w["type"]))
            if w.get("edge_radius", 0.0) > 0.0:
                raise CaseFailure("$.walls[%d].edge_radius: a box with rounded edges (wall \"%s\") is not supported "
                                  "by the YADE runner (square edges only)" % (i, w["name"]))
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
            if paper:  # the values that matter are set per contact (paper.PaperPhysics.prestep)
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
        self.index_bodies()

        sort_axis = self.per.index(False) if False in self.per else 0
        collider = InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Box_Aabb(), Bo1_Facet_Aabb()],
                                         allowBiggerThanPeriod=True, sortAxis=sort_axis, label="collider")
        newton = NewtonIntegrator(damping=0.0, gravity=tuple(self.gravity))
        if paper:
            from . import paper as paper_profile
            loop = InteractionLoop(
                [W.Ig2_Sphere_Sphere_ScGeom6D(avoidGranularRatcheting=False), W.Ig2_Box_Sphere_ScGeom6D(),
                 W.Ig2_Facet_Sphere_ScGeom6D()],
                [W.Ip2_CohFrictMat_CohFrictMat_CohFrictPhys()],
                [W.Law2_ScGeom6D_CohFrictPhys_CohesionMoment(useIncrementalForm=True, always_use_moment_law=True)])
            self.physics = paper_profile.PaperPhysics(self)
            O.engines = [ForceResetter(), collider,
                         PyRunner(command=paper_profile.PRESTEP, iterPeriod=1, initRun=True), loop,
                         PyRunner(command=paper_profile.POSTSTEP, iterPeriod=1, initRun=True), newton]
        else:
            loop = InteractionLoop([W.Ig2_Sphere_Sphere_ScGeom(), W.Ig2_Box_Sphere_ScGeom(),
                                    W.Ig2_Facet_Sphere_ScGeom()],
                                   [W.Ip2_ViscElMat_ViscElMat_ViscElPhys()],
                                   [W.Law2_ScGeom_ViscElPhys_Basic()])
            self.physics = None
            O.engines = [ForceResetter(), collider, loop, newton]
        self.refresh_motion()
        O.dt = self.dt

    def index_bodies(self):
        self.particle_body = {k: i for i, k in self.body_particle.items()}
        self.particle_ids = [self.particle_body[k] for k in range(len(self.particles))]

    # what a checkpoint keeps beside YADE's own saved scene (checkpoint.py) --------------------
    def state(self):
        return dict(walls=self.walls, gravity=self.gravity, shift=self.shift, size=self.size, rmax=self.rmax,
                    periodic=self.periodic, wall_info=self.wall_info,
                    body_wall=sorted(self.body_wall.items()), wall_bodies=sorted(self.wall_bodies.items()),
                    body_particle=sorted(self.body_particle.items()),
                    physics=self.physics.state() if self.physics is not None else None)

    def restore(self, state):
        """After O.load of the YADE scene saved with `state`: the Python side of it."""
        from yade import O
        self.O = O
        self.walls, self.gravity = state["walls"], state["gravity"]
        self.shift, self.size, self.rmax = state["shift"], state["size"], state["rmax"]
        self.periodic, self.wall_info = state["periodic"], state["wall_info"]
        self.body_wall = {int(i): k for i, k in state["body_wall"]}
        self.wall_bodies = {int(k): list(ids) for k, ids in state["wall_bodies"]}
        self.body_particle = {int(i): k for i, k in state["body_particle"]}
        self.index_bodies()
        self.physics = None
        if self.profile == "paper":
            from . import paper as paper_profile
            self.physics = paper_profile.PaperPhysics(self)
        self.reloaded(state["physics"])

    def reloaded(self, physics_state):
        """After every O.load: the engines are YADE's new objects."""
        from . import paper as paper_profile
        if self.physics is not None:
            self.physics.restore(physics_state)
            paper_profile.activate(self.physics)
        self.refresh_motion()

    @property
    def newton(self):
        return self.O.engines[-1]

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
        O = self.O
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

    # what a snapshot and a series row record ------------------------------------------------------
    def wrap(self, x, a):
        if not self.per[a]:
            return x
        L = self.hi[a] - self.lo[a]
        y = self.lo[a] + (x - self.lo[a]) % L
        return self.lo[a] if y >= self.hi[a] else y

    def snapshot_header(self, stage):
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
        return dict(format="fineflow-snapshot", version=1, solver="yade", stage=stage, time=t, step=self.O.iter,
                    box=dict(lo=self.lo, hi=self.hi, periodic=self.per), walls=walls, species=self.species)

    def snapshot_rows(self):
        rows = []
        for k, p in enumerate(self.particles):
            st = self.O.bodies[self.particle_body[k]].state
            x = [self.wrap(st.pos[a] - self.shift[a], a) for a in range(3)]
            rows.append([p["id"], p["species"], p["radius"], st.mass] + x + list(st.vel) + list(st.angVel))
        return rows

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
