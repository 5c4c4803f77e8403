"""The `paper` profile's additions to YADE's CohFrict law (yade_cases/README.md): every contact
gets the core's coefficients (`fineflow case --contact-coefficients`) before the law first sees
it; after the law, the normal and shear dashpots and the vdW force with the bed and between
particles. YADE has no law for the vdW ramp, so its force and potential are evaluated here, from
the core's per-pair parameters (A, z0, range)."""
import numpy as np

# YADE's PyRunner runs its command in __main__; the engines of the running scene are found here
ACTIVE = None
PRESTEP = "import yade_cases.paper as _p; _p.ACTIVE.prestep()"
POSTSTEP = "import yade_cases.paper as _p; _p.ACTIVE.poststep()"


def activate(physics):
    global ACTIVE
    ACTIVE = physics


def vdw_force(A, req, z0, zmax, gap):
    """The model's vdW attraction at surface gap `gap` (docs/model.md): a linear ramp below z0,
    A Req / (6 gap^2) above, zero in overlap and beyond zmax."""
    if gap <= 0 or gap > zmax:
        return 0.0
    if gap <= z0:
        return A * req / (6 * z0 * z0) * (gap / z0)
    return A * req / (6 * gap * gap)


def vdw_potential(A, req, z0, zmax, gap):
    """Its potential: zero beyond zmax, the well depth at and below contact (F = -dU/dz)."""
    if gap >= zmax:
        return 0.0
    well = A * req / (12 * z0) + A * req / 6 * (1 / z0 - 1 / zmax)
    if gap <= 0:
        return -well
    tail = A * req / 6 * (1 / max(gap, z0) - 1 / zmax)
    if gap >= z0:
        return -tail
    return -(tail + A * req / (12 * z0 ** 3) * (z0 * z0 - gap * gap))


class PaperPhysics:
    """Per-contact coefficients before the law sees a new contact; the dashpots and the vdW
    force after it."""

    def __init__(self, scene):
        if scene.coefficients is None:
            raise ValueError("the paper profile needs the core's contact coefficients")
        self.s = scene
        self.pairs, self.wall_pairs = scene.coefficients
        n = len(scene.particles)
        self.radius = np.array([p["radius"] for p in scene.particles])
        self.vdw = scene.enabled["adhesion"]
        self.rolling = scene.enabled["rolling"]
        self.tangential = scene.enabled["tangential"]
        self.cache = {}  # (id1, id2) -> contact coefficients
        self.collider_runs = -1
        self.ended = []   # contacts that ended this step (re-armed by prestep)
        self.live = set()
        if self.vdw:
            iu, ju = np.triu_indices(n, 1)
            self.iu, self.ju = iu, ju
            r = self.radius
            self.sum_r = r[iu] + r[ju]
            rows = [self.pairs[(int(i), int(j))] for i, j in zip(iu, ju)]
            self.req, self.A, self.z0, self.zmax = (np.array([c[k] for c in rows]) for k in
                                                     ("req", "hamaker", "z0", "vdw_range"))
            self.bodies = np.array([scene.particle_body[k] for k in range(n)])
            self.period = np.array([scene.hi[a] - scene.lo[a] if scene.per[a] else 0.0 for a in range(3)])
            self.adhesive_planes = []
            for k, w in enumerate(scene.walls):
                if w["type"] == "plane" and w["adhesion"]:
                    rows = [self.wall_pairs[(p, k)] for p in range(n)]
                    self.adhesive_planes.append((k,) + tuple(np.array([c[q] for c in rows]) for q in
                                                            ("req", "hamaker", "z0", "vdw_range")))
        activate(self)

    # what a checkpoint keeps (the cache is recomputed from the coefficients)
    def state(self):
        return dict(collider_runs=self.collider_runs, ended=sorted(self.ended), live=sorted(self.live))

    def restore(self, state):
        self.collider_runs = state["collider_runs"]
        self.ended = [tuple(p) for p in state["ended"]]
        self.live = set(tuple(p) for p in state["live"])

    def constants(self, id1, id2):
        """The core's coefficients of the contact between YADE bodies id1 and id2."""
        s = self.s
        if id1 in s.body_wall or id2 in s.body_wall:
            wall, part = (id1, id2) if id1 in s.body_wall else (id2, id1)
            return self.wall_pairs[(s.body_particle[part], s.body_wall[wall])]
        a, b = sorted((s.body_particle[id1], s.body_particle[id2]))
        return self.pairs[(a, b)]

    def prestep(self):
        """Give every interaction the collider proposes its physics before the InteractionLoop
        makes it real, so the law uses the model's kn, ks, kr and limits from its first step (the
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
                            tangensOfFrictionAngle=c["friction"] if self.tangential else 0.0,
                            # YADE caps the rolling moment at maxRollPl |Fn|, the model at mu_r Req Fn
                            maxRollPl=c["rolling_friction"] * c["req"] if self.rolling else 0.0, maxTwistPl=0.0,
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
        return np.array([tuple(self.s.O.bodies[int(b)].state.pos) for b in self.bodies])

    def pair_gaps(self, x):
        d = x[self.ju] - x[self.iu]
        for a in range(3):
            if self.period[a] > 0:
                d[:, a] -= self.period[a] * np.round(d[:, a] / self.period[a])
        dist = np.sqrt((d * d).sum(axis=1))
        return d, dist, dist - self.sum_r

    def plane_gaps(self, x, k):
        w = self.s.walls[k]
        disp = self.s.wall_displacement(w, self.s.O.time)
        point = np.array([w["point"][a] + disp[a] + self.s.shift[a] for a in range(3)])
        normal = np.array(w["normal"], dtype=float)
        normal /= np.linalg.norm(normal)
        return normal, (x - point) @ normal - self.radius

    def apply_vdw(self):
        from yade import Vector3
        O = self.s.O
        x = self.positions()
        d, dist, gap = self.pair_gaps(x)
        for q in np.nonzero((gap > 0) & (gap <= self.zmax))[0]:
            F = vdw_force(self.A[q], self.req[q], self.z0[q], self.zmax[q], gap[q])
            f = Vector3(*(d[q] / dist[q] * F))  # attraction: on i towards j, on j towards i
            O.forces.addF(int(self.bodies[self.iu[q]]), f)
            O.forces.addF(int(self.bodies[self.ju[q]]), -f)
        for k, req, A, Z, zmax in self.adhesive_planes:
            if not self.s.walls[k]["active"]:
                continue
            normal, gap = self.plane_gaps(x, k)
            for p in np.nonzero((gap > 0) & (gap <= zmax))[0]:
                F = vdw_force(A[p], req[p], Z[p], zmax[p], gap[p])
                O.forces.addF(int(self.bodies[p]), Vector3(*(-normal * F)))

    def vdw_energy(self):
        if not self.vdw:
            return 0.0
        x = self.positions()
        _, _, gap = self.pair_gaps(x)
        e = sum(vdw_potential(self.A[q], self.req[q], self.z0[q], self.zmax[q], gap[q]) for q in range(len(gap))
                if gap[q] < self.zmax[q])
        for k, req, A, Z, zmax in self.adhesive_planes:
            if not self.s.walls[k]["active"]:
                continue
            _, g = self.plane_gaps(x, k)
            e += sum(vdw_potential(A[p], req[p], Z[p], zmax[p], g[p]) for p in range(len(g)) if g[p] < zmax[p])
        return e
