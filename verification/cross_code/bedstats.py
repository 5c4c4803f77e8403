# The random starting assemblies of the cross-code tests and their statistical comparison; the
# assemblies themselves are measured by `fineflow metrics` (crosscode.RunFolder.metrics).
import math
import random

import numpy as np


def random_spheres(seed, n, r_lo, r_hi, lo, hi, periodic):
    """Random sequential insertion without overlap (minimum image on periodic axes)."""
    rng = random.Random(seed)
    placed = []
    period = [hi[a] - lo[a] if periodic[a] else 0.0 for a in range(3)]
    for _ in range(200000):
        if len(placed) == n:
            return placed
        r = rng.uniform(r_lo, r_hi)
        x = [rng.uniform(lo[a] + (0 if periodic[a] else r), hi[a] - (0 if periodic[a] else r)) for a in range(3)]
        ok = True
        for (y, s) in placed:
            d = [x[a] - y[a] for a in range(3)]
            for a in range(3):
                if period[a]:
                    d[a] -= period[a] * round(d[a] / period[a])
            if d[0] ** 2 + d[1] ** 2 + d[2] ** 2 < (r + s) ** 2:
                ok = False
                break
        if ok:
            placed.append((x, r))
    raise RuntimeError("could not insert %d spheres" % n)


def agree(name, core, yade, k=3.0, floor=0.0):
    """Difference of the means within k combined standard errors (seed-to-seed spread of each
    code), or `floor` when the spread happens to be smaller."""
    c, y = np.array(core), np.array(yade)
    se = math.sqrt(c.var(ddof=1) / len(c) + y.var(ddof=1) / len(y))
    tol = max(k * se, floor)
    diff = y.mean() - c.mean()
    print("%s: core %.4f +- %.4f, yade %.4f +- %.4f (seed std); difference %+.4f, tolerance %.4f"
          % (name, c.mean(), c.std(ddof=1), y.mean(), y.std(ddof=1), diff, tol))
    return abs(diff) <= tol
