# Cross-code tests, profile `paper` with vdW: the escape test (docs/study.md, Case 3, (a)) and a small
# cohesive cluster settling on the floor. In YADE the vdW force is a Python engine (pairs and
# the bed, across the periodic boundary), so these cases are kept small.
import math

import numpy as np

from crosscode import G, RHO, mass, per_seed, run_core, run_yade, write_case
from bedstats import agree, random_spheres

A, Z0 = 1.6e-19, 0.7e-9


def critical_radius():
    """Inverse of Eq. 12: the radius where the well depth equals the work of gravity over Req/4."""
    f = lambda r: 3 * A * r / (4 * math.pi * RHO * G * r ** 4 + 8 * A) - Z0
    lo, hi = 1e-6, 1e-4  # f > 0 below the root, < 0 above
    for _ in range(200):
        mid = math.sqrt(lo * hi)
        (lo, hi) = (mid, hi) if f(mid) > 0 else (lo, mid)
    return math.sqrt(lo * hi)


def escape_case(r):
    """A particle just above the bed (gap 1 pm, where the ramp force is 1/700 of its peak: a
    rounding-level overlap would instead be a contact whose dashpot holds the particle, and
    YADE's box face is exact only to rounding) launched upwards with the kinetic energy of the work
    of gravity over the vdW range, W_g = m g r/4; gravity off, so it escapes iff the well is
    shallower than W_g. Runs for zmax / v0 (the ramp, where the discretisation acts, is crossed
    within the first percent of it); then the particle escapes iff its energy, kinetic plus the
    vdW potential left (zero beyond zmax, no other force acts), is positive."""
    v0 = math.sqrt(2 * (mass(r) * G * r / 4) / mass(r))
    return {"case_type": "scene", "gravity": [0, 0, 0],
            "domain": {"lo": [-1e-4, -1e-4, 0], "hi": [1e-4, 1e-4, 2e-4]},
            "duration": (r / 4) / v0, "output": {"vtk": False},
            "walls": [{"name": "bed", "type": "plane", "point": [0, 0, 0], "normal": [0, 0, 1]}],
            "particles": [{"radius": r, "position": [0, 0, r + 1e-12], "velocity": [0, 0, v0]}]}


def vdw_potential(r, gap):
    zmax = r / 4
    if gap >= zmax:
        return 0.0
    tail = A * r / 6 * (1 / max(gap, Z0) - 1 / zmax)
    return -tail if gap >= Z0 else -(tail + A * r / (12 * Z0 ** 3) * (Z0 ** 2 - gap ** 2))


def escaped(run, r):
    _, d = run.snapshot("final")
    return 0.5 * mass(r) * d["vz"][0] ** 2 + vdw_potential(r, d["z"][0] - r) > 0 and d["vz"][0] > 0


def bisect(runner, tmp_path, tag, lo, hi, iterations):
    for k in range(iterations):
        mid = 0.5 * (lo + hi)
        f = write_case(tmp_path / ("%s%d.json" % (tag, k)), escape_case(mid))
        if escaped(runner(str(f), str(tmp_path / ("%s%d" % (tag, k)))), mid):
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def test_escape_critical_radius(tmp_path):
    rc = critical_radius()
    # a bracket of +-8% around Eq. 12 and 5 halvings: the bisection's own resolution is 0.25%
    lo, hi = 0.92 * rc, 1.08 * rc
    core = bisect(run_core, tmp_path, "core", lo, hi, 5)
    yade = bisect(run_yade, tmp_path, "yade", lo, hi, 5)
    print("critical radius: core %.4f um, yade %.4f um (%+.2f%%), Eq. 12 %.4f um (core %+.2f%%)"
          % (core * 1e6, yade * 1e6, 100 * (yade / core - 1), rc * 1e6, 100 * (core / rc - 1)))
    assert abs(yade / core - 1) <= 0.02  # critical radius within 2% (docs/study.md, Case 3, (a))
    assert abs(core / rc - 1) <= 0.02    # and on Eq. 12 (the core's own test, finer dt: 2%)


SEEDS = (1, 2, 3)


def cluster_case(seed):
    """48 fines (radii 8-12 um) loosely placed just above the bed of a box periodic in x and y,
    thrown down at 0.05 m/s (gravity alone would take milliseconds at this scale), stick to the
    bed and to each other (vdW) and come to rest within 1.5 ms (1 ms is too short: the rms
    speed is then 3-5 mm/s and the coordination still rising) (YADE runs this at ~1e4
    particle-steps/s: the Python dashpot and vdW engines; hence small)."""
    L = 90e-6
    spheres = random_spheres(seed, 48, 8e-6, 12e-6, [0, 0, 0], [L, L, 80e-6], [True, True, False])
    return {"case_type": "scene", "seed": seed,
            "domain": {"lo": [0, 0, 0], "hi": [L, L, 2e-4], "periodic": [True, True, False]},
            "duration": 1.5e-3, "output": {"vtk": False},
            "walls": [{"name": "bed", "type": "plane", "point": [0, 0, 0], "normal": [0, 0, 1]}],
            "particles": [{"radius": r, "position": x, "velocity": [0, 0, -0.05]} for x, r in spheres]}


def test_cohesive_cluster_statistics(tmp_path):
    def measure(code, run):
        _, d = run.snapshot("final")
        _, values = run.metrics()
        return {"z": values[("mean_contact_count", "final")], "height": float(np.mean(d["z"])) * 1e6,
                "rate": run.run["particle_steps_per_second"],
                "speed": float(np.sqrt(np.mean(d["vx"] ** 2 + d["vy"] ** 2 + d["vz"] ** 2)))}
    m = per_seed(tmp_path, "cluster", cluster_case, SEEDS, measure)
    for code in m:
        print("%s: rms speed at the end %s m/s, throughput %s particle-steps/s"
              % (code, ["%.2e" % v for v in m[code]["speed"]], ["%.3g" % v for v in m[code]["rate"]]))
        assert max(m[code]["speed"]) < 5e-3, "at rest: a tenth of the throw speed"
    # difference of means within 3 combined standard errors of the seed-to-seed spread; floors
    # (0.2 contacts per particle, 1 um) below which three seeds resolve nothing; contacts as
    # `fineflow metrics` counts them (the bed included)
    assert agree("mean contact count", m["core"]["z"], m["yade"]["z"], floor=0.2)
    assert agree("mean centre height (um)", m["core"]["height"], m["yade"]["height"], floor=1.0)
