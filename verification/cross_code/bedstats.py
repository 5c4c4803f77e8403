# Measures of a settled assembly from a snapshot, shared by both codes' runs, and the
# statistical comparison of the cross-code tests.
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


def contacts(header, d, gap=0.0):
    """Particle pairs closer than `gap` (overlap > -gap), minimum image on periodic axes."""
    lo, hi, per = header["box"]["lo"], header["box"]["hi"], header["box"]["periodic"]
    x = np.stack([d["x"], d["y"], d["z"]], axis=1)
    r = d["radius"]
    i, j = np.triu_indices(len(r), 1)
    v = x[j] - x[i]
    for a in range(3):
        if per[a]:
            L = hi[a] - lo[a]
            v[:, a] -= L * np.round(v[:, a] / L)
    dist = np.sqrt((v * v).sum(axis=1))
    return int(np.count_nonzero(dist < r[i] + r[j] + gap))


def coordination(header, d):
    return 2.0 * contacts(header, d) / len(d["radius"])


def slab_volume(r, zc, z_lo, z_hi):
    """Volume of a sphere (radius r, centre height zc) between two horizontal planes."""
    def below(h):  # volume of the sphere below height h
        t = np.clip(h - (zc - r), 0.0, 2 * r)
        return math.pi * t * t * (3 * r - t) / 3.0
    return below(z_hi) - below(z_lo)


def solid_fraction(header, d, lo_frac=0.2, hi_frac=0.7):
    """Solids in a horizontal slab between lo_frac and hi_frac of the bed height (the top of the
    highest sphere), over the whole domain cross-section."""
    lo, hi = header["box"]["lo"], header["box"]["hi"]
    top = float(np.max(d["z"] + d["radius"]))
    z_lo, z_hi = lo[2] + lo_frac * (top - lo[2]), lo[2] + hi_frac * (top - lo[2])
    v = sum(slab_volume(r, z, z_lo, z_hi) for r, z in zip(d["radius"], d["z"]))
    return v / ((hi[0] - lo[0]) * (hi[1] - lo[1]) * (z_hi - z_lo))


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
