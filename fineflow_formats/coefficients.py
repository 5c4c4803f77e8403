"""The contact coefficients `fineflow case CASE --contact-coefficients FILE` exports
(docs/formats.md): every contact's coefficients as the engine computes them. The core is the
writer; this is the one reader (the YADE runner's paper profile takes them as they are)."""
import json

import numpy as np

MAGIC = "# fineflow-contact-coefficients "
COLUMNS = ["i", "j", "wall", "kn", "ks", "eta_n", "eta_s", "kr", "friction", "rolling_friction", "req",
           "hamaker", "z0", "vdw_range"]


class CoefficientsError(ValueError):
    """The file is not a contact-coefficients file this reader knows."""


def read_contact_coefficients(path):
    """{(i, j): row} for particle pairs and {(i, wall): row} for particles on walls, each row a
    dict of the coefficient columns (kn ... vdw_range)."""
    with open(path) as f:
        first = f.readline()
        if not first.startswith(MAGIC):
            raise CoefficientsError("%s: line 1 does not start with %r" % (path, MAGIC.strip()))
        header = json.loads(first[len(MAGIC):])
        if header.get("format") != "fineflow-contact-coefficients" or header.get("version") != 1:
            raise CoefficientsError("%s: format %r version %r; this reader knows fineflow-contact-coefficients version 1"
                                    % (path, header.get("format"), header.get("version")))
        columns = f.readline().strip().split(",")
        if columns != COLUMNS:
            raise CoefficientsError("%s: line 2: columns %s, expected %s" % (path, columns, COLUMNS))
        rows = np.loadtxt(f, delimiter=",", ndmin=2)
    pairs, walls = {}, {}
    names = COLUMNS[3:]
    for r in rows:
        c = dict(zip(names, (float(v) for v in r[3:])))
        i, j, wall = int(r[0]), int(r[1]), int(r[2])
        if wall < 0:
            pairs[(i, j)] = c
        else:
            walls[(i, wall)] = c
    return pairs, walls
