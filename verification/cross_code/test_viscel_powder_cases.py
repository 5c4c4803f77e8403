# Cross-code tests of the powder case types in YADE (yade_cases/run_case.py), profile
# `yade_viscel`: the same case files as `fineflow run`, started from the world the core exports
# (`fineflow case --initial-world`), measured by `fineflow metrics` unchanged.
from crosscode import per_seed, run_core, run_yade, same_dt, write_case
from bedstats import agree


def metrics(run):
    return run.metrics()


def test_spreading_runs_every_stage(tmp_path):
    """A smoke spreading case, shortened (deposition capped at 4 ms, two blade stages 50 um
    apart, 150 um of travel), runs in YADE through the core's stages into a run folder that
    `fineflow metrics` measures like the core's."""
    f = write_case(tmp_path / "spreading.json", {
        "case_type": "spreading", "scale": "smoke", "seed": 3, "model": {"profile": "yade_viscel"},
        "output": {"vtk": False}, "deposition": {"max_time": "4 ms"},
        "spreading": {"stages": 2, "stage_spacing": "50 um", "max_travel": "150 um"}})
    core = run_core(str(f), str(tmp_path / "core"))
    yade = run_yade(str(f), str(tmp_path / "yade"))
    same_dt(core, yade)
    assert yade.run["solver"] == "yade" and yade.run["case_id"] == core.run["case_id"]
    assert yade.stages() == core.stages() == ["inserted", "deposited", "blade_1", "blade_2", "final"]
    # the same start: the core's inserted pile (positions to the rounding of YADE's cell shift,
    # ~1e-19 m; the rest bit for bit)
    _, a = core.snapshot("inserted")
    _, b = yade.snapshot("inserted")
    for column in ("id", "species", "radius", "mass"):
        assert (a[column] == b[column]).all(), column
    for column in ("x", "y", "z"):
        assert abs(a[column] - b[column]).max() < 1e-15, column
    # the same stage logic: deposition ends at max_time after the same number of steps, the
    # blade travels the maximum (150 um) in both
    assert yade.run["deposition"]["pile"]["steps"] == core.run["deposition"]["pile"]["steps"]
    assert yade.run["steps"] == core.run["steps"]
    assert yade.run["end_reason"] == core.run["end_reason"] == "maximum travel"
    h, _ = yade.snapshot("final")
    walls = {w["name"]: w for w in h["walls"]}
    assert not walls["front_wall"]["active"] and not walls["gap_closure"]["active"]
    assert abs(walls["blade"]["center"][0] + walls["blade"]["half_extents"][0] - 150e-6) < 1e-9
    doc_c, mc = metrics(core)
    doc_y, my = metrics(yade)
    assert doc_y["solver"] == "yade" and doc_y["missing_stages"] == []
    assert set(mc) == set(my), "the same metrics for both solvers"
    assert my[("pile_particles", "deposited")] == mc[("pile_particles", "deposited")]


SEEDS = (1, 2, 3, 4)


def repose_case(seed):
    """Smoke repose (150 particles in a 320 um cylinder), shortened for CI: the lift at 50 mm/s
    and each settling phase capped at 10 ms. Without rolling resistance (yade_viscel) a heap of
    spheres on a smooth bed never comes to rest (at the smoke scale's 0.3 s cap the core's heap
    is flat), so the heap is compared 10 ms after the lift, at the same time in both codes."""
    return {"case_type": "repose", "scale": "smoke", "seed": seed, "model": {"profile": "yade_viscel"},
            "output": {"vtk": False}, "deposition": {"max_time": "10 ms"}, "cylinder": {"lift_speed": "50 mm/s"}}


def test_repose_heap_statistics(tmp_path):
    def measure(code, run):
        assert run.stages() == ["inserted", "filled", "lifted", "final"]
        _, values = metrics(run)
        if code == "yade":
            built = run.run["walls_built"]["cylinder"]
            print("yade cylinder: %d segments, corners %.3g um outside the circle"
                  % (built["facet_segments"], built["corner_deviation"] * 1e6))
        return {"angle_2h_d": values[("repose_angle_2h_d", "final")],
                "angle_fit": values[("repose_angle_fit", "final")],
                "height_um": values[("heap_height", "final")] * 1e6,
                "rate": run.run["particle_steps_per_second"]}
    m = per_seed(tmp_path, "repose", repose_case, SEEDS, measure)
    for code in m:
        print("%s: throughput %s particle-steps/s" % (code, ["%.3g" % v for v in m[code]["rate"]]))
    # difference of the means within 3 combined standard errors of the seed-to-seed spread;
    # floors (1 degree, 10 um) below which four seeds resolve nothing
    assert agree("repose angle 2h/d (deg)", m["core"]["angle_2h_d"], m["yade"]["angle_2h_d"], floor=1.0)
    assert agree("repose angle fit (deg)", m["core"]["angle_fit"], m["yade"]["angle_fit"], floor=1.0)
    assert agree("heap height (um)", m["core"]["height_um"], m["yade"]["height_um"], floor=10.0)
