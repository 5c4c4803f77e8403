# Cross-code test, profile `yade_viscel`: a bed of 300 particles (radii 20-30 um) poured on a
# floor between two side walls, periodic in y, settled in both codes from the same case files
# (three seeds). The trajectories are chaotic, so the comparison is statistical: the difference
# of the mean solid fraction (`slab_solid_fraction`, 0.2-0.7 of the bed height) and mean contact
# count (walls included) of `fineflow metrics` must lie within 3 combined standard errors
# of the seed-to-seed spread (floors: 0.01 in solid fraction, 0.1 in coordination, below which
# three seeds cannot resolve anything).
import numpy as np

from crosscode import per_seed
from bedstats import agree, random_spheres

SEEDS = (1, 2, 3)
N, R_LO, R_HI = 300, 20e-6, 30e-6
LX, LY, HZ = 600e-6, 300e-6, 450e-6


def bed_case(seed):
    spheres = random_spheres(seed, N, R_LO, R_HI, [0, 0, 0], [LX, LY, HZ], [False, True, False])
    return {"case_type": "scene", "seed": seed, "model": {"profile": "yade_viscel"},
            "domain": {"lo": [0, 0, 0], "hi": [LX, LY, HZ], "periodic": [False, True, False]},
            "duration": 0.02, "output": {"vtk": False},
            "walls": [{"name": "floor", "type": "plane", "point": [0, 0, 0], "normal": [0, 0, 1]},
                      {"name": "left", "type": "plane", "point": [0, 0, 0], "normal": [1, 0, 0]},
                      {"name": "right", "type": "plane", "point": [LX, 0, 0], "normal": [-1, 0, 0]}],
            "particles": [{"radius": r, "position": x} for x, r in spheres]}


def test_settled_bed_statistics(tmp_path):
    def measure(code, run):
        _, d = run.snapshot("final")
        v2 = d["vx"] ** 2 + d["vy"] ** 2 + d["vz"] ** 2
        _, values = run.metrics()
        return {"phi": values[("slab_solid_fraction", "final")], "z": values[("mean_contact_count", "final")],
                "ke": float(np.sqrt(v2.mean())),
                "rate": run.run["particle_steps_per_second"]}
    measures = per_seed(tmp_path, "bed", bed_case, SEEDS, measure)
    for code in measures:
        print("%s: rms speed at the end %s m/s; throughput %s particle-steps/s"
              % (code, ["%.2e" % v for v in measures[code]["ke"]], ["%.3g" % v for v in measures[code]["rate"]]))
        # settled: the rms speed is far below the free-fall speed over a particle size (~0.02 m/s)
        assert max(measures[code]["ke"]) < 2e-3
    assert agree("solid fraction", measures["core"]["phi"], measures["yade"]["phi"], floor=0.01)
    assert agree("mean contact count", measures["core"]["z"], measures["yade"]["z"], floor=0.1)
