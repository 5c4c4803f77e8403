# Cross-code tests, profile `paper`: single contacts run by both codes from the same case file.
# Both use velocity Verlet / leapfrog (the same trajectory at the steps), the same dt and the
# same per-contact constants, so they agree far better than the tolerances asked for (0.5%
# for collisions, 1% for decelerations); the tolerances are stated per test.
import math

import numpy as np
import pytest

from crosscode import E_C, G, mass, run_core, run_yade, same_dt, write_case

MU, MU_R, E = 0.35, 0.2, 0.6
BETA = -math.log(E) / math.sqrt(math.log(E) ** 2 + math.pi ** 2)


def collision_time(kn, mc):
    return math.pi / (math.sqrt(kn / mc) * math.sqrt(1 - BETA ** 2))


def impact_case(r, speed, wall):
    """Head-on pair (kn = 2 Ec (R1+R2)) or wall impact (kn = 4 Ec R), gravity and vdW off,
    200 steps per contact, a snapshot every step."""
    m = mass(r)
    kn, mc = 4 * E_C * r, (m if wall else m / 2)
    tc = collision_time(kn, mc)
    gap = 0.05 * speed * tc
    dt = tc / 200
    if wall:
        particles = [{"radius": r, "position": [0, 0, r + gap], "velocity": [0, 0, -speed]}]
        walls = [{"name": "floor", "type": "plane", "point": [0, 0, 0], "normal": [0, 0, 1]}]
    else:
        particles = [{"radius": r, "position": [-r - gap / 2, 0, 0], "velocity": [speed / 2, 0, 0]},
                     {"radius": r, "position": [r + gap / 2, 0, 0], "velocity": [-speed / 2, 0, 0]}]
        walls = []
    case = {"case_type": "scene", "gravity": [0, 0, 0], "model": {"adhesion": "none"},
            "domain": {"lo": [-20 * r] * 3, "hi": [20 * r] * 3},
            "duration": 1.3 * tc, "timestep": {"dt": dt}, "output": {"interval": dt, "vtk": False},
            "particles": particles, "walls": walls}
    return case, tc, kn, mc


def impact_measures(run, r, wall):
    """Restitution, contact duration (overlap crossings interpolated between steps) and peak
    normal force (m |dv|/dt between consecutive snapshots) of one run."""
    hist = run.history()
    t = np.array([h[0] for h in hist])
    if wall:
        overlap = np.array([r - d["z"][0] for _, d in hist])
        v = np.array([-d["vz"][0] for _, d in hist])       # approach speed
    else:
        overlap = np.array([2 * r - (d["x"][1] - d["x"][0]) for _, d in hist])
        v = np.array([d["vx"][0] - d["vx"][1] for _, d in hist])
    on = np.nonzero(overlap > 0)[0]
    a, b = on[0], on[-1]
    t_in = t[a - 1] + (t[a] - t[a - 1]) * (-overlap[a - 1]) / (overlap[a] - overlap[a - 1])
    t_out = t[b] + (t[b + 1] - t[b]) * overlap[b] / (overlap[b] - overlap[b + 1])
    vel = np.array([d["vz"][0] if wall else d["vx"][0] for _, d in hist])
    force = mass(r) * np.abs(np.diff(vel)) / np.diff(t)
    return {"restitution": -v[-1] / v[0], "duration": t_out - t_in, "peak_force": force.max()}


@pytest.mark.parametrize("wall", [False, True], ids=["binary", "wall"])
@pytest.mark.parametrize("r,speed", [(25e-6, 0.1), (10e-6, 1.0)])
def test_impact_agrees(tmp_path, wall, r, speed):
    case, tc, kn, mc = impact_case(r, speed, wall)
    f = write_case(tmp_path / "case.json", case)
    core, yade = run_core(str(f), str(tmp_path / "core")), run_yade(str(f), str(tmp_path / "yade"))
    same_dt(core, yade)
    mc_, my = impact_measures(core, r, wall), impact_measures(yade, r, wall)
    # closed form of the linear spring-dashpot: the peak of kn x + eta x' on the damped sine
    w = math.sqrt(kn / mc) * math.sqrt(1 - BETA ** 2)
    z = BETA / math.sqrt(1 - BETA ** 2)
    ts = np.linspace(0, tc, 20001)
    x = speed / w * np.exp(-z * w * ts) * np.sin(w * ts)
    xd = speed * np.exp(-z * w * ts) * (np.cos(w * ts) - z * np.sin(w * ts))
    peak = np.max(kn * x + 2 * BETA * math.sqrt(mc * kn) * xd)
    expected = {"restitution": E, "duration": tc, "peak_force": peak}
    for k in expected:
        print("%s %s: core %.6g, yade %.6g (%+.2e), closed form %.6g"
              % ("wall" if wall else "pair", k, mc_[k], my[k], my[k] / mc_[k] - 1, expected[k]))
        # restitution, contact duration and peak force within 0.5% of each other
        assert my[k] == pytest.approx(mc_[k], rel=5e-3), k
        # and both on the closed form (200 steps per contact: discretisation well below 0.5%)
        assert mc_[k] == pytest.approx(expected[k], rel=5e-3), k


def sphere_on_floor_case(r, v0, w0, duration):
    """A sphere touching a floor (gap 0, so no initial overlap), moving along x, spin w0 about y."""
    return {"case_type": "scene", "model": {"adhesion": "none"},
            "domain": {"lo": [-0.01, -0.0005, 0], "hi": [0.01, 0.0005, 0.001], "periodic": [False, True, False]},
            "duration": duration, "output": {"interval": duration / 50, "vtk": False},
            "walls": [{"name": "floor", "type": "plane", "point": [0, 0, 0], "normal": [0, 0, 1]}],
            "particles": [{"radius": r, "position": [0, 0, r], "velocity": [v0, 0, 0],
                           "angular_velocity": [0, w0, 0]}]}


def deceleration(run, t_from, t_to):
    hist = run.history()
    t = np.array([h[0] for h in hist])
    v = np.array([d["vx"][0] for _, d in hist])
    keep = (t >= t_from) & (t <= t_to)
    return -np.polyfit(t[keep], v[keep], 1)[0]


@pytest.mark.parametrize("rolling", [False, True], ids=["sliding", "rolling"])
def test_sphere_on_wall_deceleration(tmp_path, rolling):
    r, v0 = 50e-6, 0.01
    if rolling:  # pure rolling: the rolling moment at its cap mu_r R Fn, a = 5/7 mu_r g
        case, window, expected = sphere_on_floor_case(r, v0, v0 / r, 3e-3), (0.2e-3, 3e-3), 5 / 7 * MU_R * G
    else:        # sliding from rest in spin: a = mu g until rolling sets in at ~1.4 ms
        case, window, expected = sphere_on_floor_case(r, v0, 0.0, 1.1e-3), (0.1e-3, 1.0e-3), MU * G
    f = write_case(tmp_path / "case.json", case)
    core, yade = run_core(str(f), str(tmp_path / "core")), run_yade(str(f), str(tmp_path / "yade"))
    same_dt(core, yade)
    ac, ay = deceleration(core, *window), deceleration(yade, *window)
    print("%s: deceleration core %.6g, yade %.6g (%+.2e), closed form %.6g m/s^2"
          % ("rolling" if rolling else "sliding", ac, ay, ay / ac - 1, expected))
    assert ay == pytest.approx(ac, rel=1e-2)        # within 1% of each other
    assert ac == pytest.approx(expected, rel=1e-2)  # and both on the closed form
