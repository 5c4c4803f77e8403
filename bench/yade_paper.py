# Throughput of the `paper` profile in YADE (yade_cases/): the scene the YADE runner builds for a
# case file, stepped a fixed number of steps from its initial world or from a snapshot.
#
#   yade -n -j 1 -x bench/yade_paper.py CASE.json STEPS [--start SNAPSHOT.csv] [--warmup N]
#        [--source DIR] [--cache DIR] [--profile] [--sections] [--api-costs] [--fineflow BINARY]
#
# --start: particle positions and velocities (by id) from a snapshot of the same case, e.g. the
#   core's `deposited` stage (a dense pile); without it the run starts from the case's initial
#   world (particles falling).
# --source: the repository whose yade_cases/ is imported (default: this one), so that two
#   versions of the engines can be timed alternately on the same workload.
# --cache: a folder for the core's export of the case (initial world and contact coefficients),
#   reused by later runs of the same case file (remove it when the core changes).
# --profile: per-engine times (YADE's timingEnabled) and a cProfile of the Python engines' calls,
#   on stderr.
# --sections: CPU time per step of each method of the paper engines (process_time around
#   each call), on stderr and under "sections_ms_per_step".
# --api-costs: after the warm-up, the CPU time per call of YADE's Python API on the scene's
#   state (interaction iteration, geom and phys attributes, body state, force accumulation,
#   bulk accessors), on stderr and under "api_costs_us" in the result.
# After `--warmup` steps (default 200), STEPS steps are timed; the last line on stdout is
#   YADE_PAPER_BENCH {"particles", "steps", "wall_seconds", "cpu_seconds",
#                     "particle_steps_per_second" (wall), "particle_steps_per_cpu_second",
#                     "interactions", "real_interactions", "source", ...}
# cpu_seconds is the process's CPU time (all threads): on a shared machine it is the measure
# that does not depend on the share of a core the process got.
import json
import os
import sys
import time


def fail(msg):
    sys.stderr.write("yade_paper.py: error: %s\n" % msg)
    sys.stderr.flush()
    os._exit(2)


def arguments(argv):
    args = list(argv[1:])
    opts = {"--start": None, "--warmup": "200", "--source": None, "--cache": None,
            "--fineflow": os.environ.get("FINEFLOW_BINARY")}
    flags = {"--profile": False, "--api-costs": False, "--sections": False}
    for name in list(opts):
        if name in args:
            k = args.index(name)
            if k + 1 >= len(args):
                fail("%s needs a value" % name)
            opts[name] = args[k + 1]
            del args[k:k + 2]
    for name in flags:
        if name in args:
            flags[name] = True
            args.remove(name)
    if len(args) != 2:
        fail("usage: yade -n -j 1 -x bench/yade_paper.py CASE.json STEPS [--start SNAPSHOT.csv] [--warmup N] "
             "[--source DIR] [--cache DIR] [--profile] [--sections] [--api-costs] [--fineflow BINARY]")
    try:
        steps, warmup = int(args[1]), int(opts["--warmup"])
    except ValueError:
        fail("STEPS and --warmup must be integers, got %r and %r" % (args[1], opts["--warmup"]))
    if steps < 1 or warmup < 0:
        fail("STEPS must be >= 1 and --warmup >= 0")
    return args[0], steps, warmup, opts, flags


def api_costs(scene):
    """CPU microseconds per call of the Python API the paper engines use, on this scene."""
    from yade import O, Vector3
    import yade._utils as U
    costs = {}
    inter = list(O.interactions)
    bodies = scene.particle_ids
    nI, nB = len(inter), len(bodies)

    def timed(name, f, count, repeat=3):
        best = None
        for _ in range(repeat):
            t = time.process_time()
            f()
            dt = time.process_time() - t
            best = dt if best is None else min(best, dt)
        costs[name] = best / count * 1e6

    timed("iterate O.interactions (per real interaction)", lambda: [None for i in O.interactions], nI)
    timed("O.interactions.all(False) (per interaction)", lambda: O.interactions.all(False), len(O.interactions))
    timed("i.id1", lambda: [i.id1 for i in inter], nI)
    timed("i.geom", lambda: [i.geom for i in inter], nI)
    timed("i.phys", lambda: [i.phys for i in inter], nI)
    timed("i.isReal", lambda: [i.isReal for i in inter], nI)
    geoms = [i.geom for i in inter]
    physs = [i.phys for i in inter]
    timed("g.normal (Vector3)", lambda: [g.normal for g in geoms], nI)
    timed("g.penetrationDepth", lambda: [g.penetrationDepth for g in geoms], nI)
    timed("g.shearInc", lambda: [g.shearInc for g in geoms], nI)
    timed("g.contactPoint", lambda: [g.contactPoint for g in geoms], nI)
    timed("ph.shearForce", lambda: [p.shearForce for p in physs], nI)
    timed("ph.kn", lambda: [p.kn for p in physs], nI)
    timed("tuple(g.normal)", lambda: [tuple(g.normal) for g in geoms], nI)
    timed("O.bodies[id]", lambda: [O.bodies[b] for b in bodies], nB)
    states = [O.bodies[b].state for b in bodies]
    timed("O.bodies[id].state.pos", lambda: [O.bodies[b].state.pos for b in bodies], nB)
    timed("state.pos (state held)", lambda: [s.pos for s in states], nB)
    timed("state.vel (state held)", lambda: [s.vel for s in states], nB)
    timed("tuple(state.pos) (state held)", lambda: [tuple(s.pos) for s in states], nB)
    timed("Vector3(x, y, z)", lambda: [Vector3(1.0, 2.0, 3.0) for b in bodies], nB)
    zero = Vector3(0, 0, 0)
    timed("O.forces.addF(id, Vector3)", lambda: [O.forces.addF(b, zero) for b in bodies], nB)
    timed("O.forces.addF(id, (x, y, z))", lambda: [O.forces.addF(b, (0.0, 0.0, 0.0)) for b in bodies], nB)
    timed("v[0], v[1], v[2] of state.vel (state held)", lambda: [(v[0], v[1], v[2]) for v in [s.vel for s in states]], nB)
    rows = [[1.0, 2.0, 3.0]] * nB
    timed("O.forces.addF(id, list)", lambda: [O.forces.addF(b, r) for b, r in zip(bodies, rows)], nB)
    trows = [(1.0, 2.0, 3.0 + k) for k in range(nB)]
    timed("O.forces.addF(id, tuple)", lambda: [O.forces.addF(b, r) for b, r in zip(bodies, trows)], nB)
    timed("O.forces.addT(id, tuple)", lambda: [O.forces.addT(b, r) for b, r in zip(bodies, trows)], nB)
    timed("O.forces.f(id)", lambda: [O.forces.f(b) for b in bodies], nB)
    timed("i.phys.shearForce.squaredNorm()", lambda: [i.phys.shearForce.squaredNorm() for i in inter], nI)
    timed("(i.id1, i.id2, i.geom.penetrationDepth)", lambda: [(i.id1, i.id2, i.geom.penetrationDepth) for i in inter], nI)
    timed("i.cellDist", lambda: [i.cellDist for i in inter], nI)
    timed("O.interactions.countReal()", lambda: [O.interactions.countReal() for _ in range(100)], 100)
    timed("O.interactions[id1, id2]", lambda: [O.interactions[i.id1, i.id2] for i in inter], nI)
    from operator import attrgetter, itemgetter
    xyz = itemgetter(0, 1, 2)
    timed("map(itemgetter(0,1,2), map(attrgetter('vel'), states))", lambda: list(map(xyz, map(attrgetter("vel"), states))), nB)
    timed("map(Vector3.squaredNorm, map(attrgetter('shearForce'), phys))",
          lambda: list(map(Vector3.squaredNorm, map(attrgetter("shearForce"), physs))), nI)
    timed("map(attrgetter('isReal'), interactions)", lambda: list(map(attrgetter("isReal"), inter)), nI)
    trows = [(1.0, 2.0, 3.0 + k) for k in range(nB)]
    timed("map(O.forces.addF, ids, tuples)", lambda: list(map(O.forces.addF, bodies, trows)), nB)
    lrows = [[1.0, 2.0, 3.0 + k] for k in range(nB)]
    timed("map(O.forces.addF, ids, lists)", lambda: list(map(O.forces.addF, bodies, lrows)), nB)
    timed("_utils.coordsAndDisplacements(axis) (per body)", lambda: U.coordsAndDisplacements(0), len(O.bodies))
    for name, v in costs.items():
        sys.stderr.write("api cost %-50s %8.3f us\n" % (name, v))
    scene.api_costs = dict(costs, interactions=nI, bodies=nB)


def main(argv):
    case_file, steps, warmup, opts, flags = arguments(argv)
    here = os.path.dirname(os.path.dirname(os.path.abspath(sys.argv[0])))
    source = os.path.abspath(opts["--source"] or here)
    sys.path.insert(0, source)
    from yade_cases import export as ex
    from yade_cases.scene import Scene
    binary = opts["--fineflow"] or os.path.join(here, "build", "release", "fineflow")

    t_setup = time.monotonic()
    cache = opts["--cache"]
    if cache is None:
        import tempfile
        cache = tempfile.mkdtemp(prefix="yade_paper_bench_")
    os.makedirs(cache, exist_ok=True)
    world_file, coefficients_file = ex.work_files(cache, "initial_world")
    info_file = os.path.join(cache, "export.json")
    with open(case_file) as f:
        case_text = f.read()
    info = None
    if os.path.exists(info_file):
        with open(info_file) as f:
            saved = json.load(f)
        if saved.get("case_text") == case_text and os.path.exists(coefficients_file):
            info = saved["info"]
    if info is None:
        try:
            info = ex.export_case(binary, case_file, world_file, coefficients_file)
        except ex.CaseFailure as e:
            fail(str(e))
        with open(info_file, "w") as f:
            json.dump(dict(case_text=case_text, info=info), f)
    if info["canonical"]["model"]["profile"] != "paper":
        fail("%s: model.profile is %r; this benchmark times the paper profile" % (case_file,
                                                                                info["canonical"]["model"]["profile"]))
    world = ex.read_initial_world(info)
    coefficients = ex.read_contact_coefficients(coefficients_file)
    if opts["--start"]:
        from fineflow_formats.snapshots import read_snapshot
        snap = read_snapshot(opts["--start"]).data
        row = {int(i): k for k, i in enumerate(snap["id"])}
        for p in world["particles"]:
            if p["id"] not in row:
                fail("%s has no particle with id %d" % (opts["--start"], p["id"]))
            k = row[p["id"]]
            if abs(snap["radius"][k] - p["radius"]) > 1e-12 * p["radius"]:
                fail("%s: particle %d has radius %g, the case's has %g" % (opts["--start"], p["id"],
                                                                           snap["radius"][k], p["radius"]))
            p["position"] = [float(snap[c][k]) for c in "xyz"]
            p["velocity"] = [float(snap[c][k]) for c in ("vx", "vy", "vz")]
            p["angular_velocity"] = [float(snap[c][k]) for c in ("wx", "wy", "wz")]
    scene = Scene(info, world, coefficients)
    scene.build()
    O = scene.O
    setup = time.monotonic() - t_setup
    n = len(scene.particles)
    for _ in range(warmup):
        O.step()

    if flags["--api-costs"]:
        api_costs(scene)
    profiler = None
    if flags["--profile"]:
        import cProfile
        from yade_cases import paper
        O.timingEnabled = True
        for e in O.engines:
            e.execTime, e.execCount = 0, 0
        profiler = cProfile.Profile()
        physics = paper.ACTIVE
        for name in ("prestep", "poststep"):
            bound = getattr(physics, name)
            setattr(physics, name, lambda f=bound: profiler.runcall(f))
    sections = None
    if flags["--sections"]:
        from yade_cases import paper
        physics = paper.ACTIVE
        sections = {}
        names = ["prestep", "poststep", "body_positions", "update_contacts", "velocities", "dashpots",
                 "apply_vdw", "neighbour_pairs", "add_to_bodies"]
        for name in names:
            if not hasattr(physics, name):
                continue
            def timed_call(*a, f=getattr(physics, name), name=name):
                t = time.process_time()
                try:
                    return f(*a)
                finally:
                    sections[name] = sections.get(name, 0.0) + time.process_time() - t
            setattr(physics, name, timed_call)
    w0, c0 = time.monotonic(), time.process_time()
    for _ in range(steps):
        O.step()
    wall, cpu = time.monotonic() - w0, time.process_time() - c0
    real = sum(1 for i in O.interactions)
    result = dict(api_costs_us=getattr(scene, "api_costs", None), particles=n, steps=steps, warmup=warmup, wall_seconds=wall, cpu_seconds=cpu,
                  particle_steps_per_second=n * steps / wall, particle_steps_per_cpu_second=n * steps / cpu,
                  interactions=len(O.interactions), real_interactions=real, source=source,
                  start=opts["--start"], case=case_file, setup_seconds=setup, iter=O.iter)
    if sections is not None:
        result["sections_ms_per_step"] = {k: v * 1e3 / steps for k, v in sections.items()}
        sys.stderr.write("CPU ms per step: " + ", ".join("%s %.3f" % (k, v * 1e3 / steps)
                                                         for k, v in sections.items()) + "\n")
    if profiler is not None:
        import io
        import pstats
        lines = ["engine times (timingEnabled), ms per step:"]
        for e in O.engines:
            lines.append("  %-40s %8.3f" % (type(e).__name__ + (" " + e.label if e.label else ""),
                                             e.execTime / 1e6 / steps))
        s = io.StringIO()
        pstats.Stats(profiler, stream=s).sort_stats("tottime").print_stats(25)
        sys.stderr.write("\n".join(lines) + "\n" + s.getvalue())
        result["engine_ms_per_step"] = {type(e).__name__ + ("_" + e.label if e.label else "") + "_%d" % k:
                                        e.execTime / 1e6 / steps for k, e in enumerate(O.engines)}
    sys.stdout.write("YADE_PAPER_BENCH " + json.dumps(result) + "\n")
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)


if __name__ == "__main__":
    main(sys.argv)
