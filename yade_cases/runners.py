"""One runner per case type, each mirroring its runner in core/cases/ (stages, triggers, check
cadence). The powder runners record their progress (checkpoint.Progress), so that a resumed run
re-enters them where the checkpoint was taken; the scene and escape runners are short and, as
in the core, start again from the beginning."""
import json
import math
import os
import sys

import numpy as np

from .export import export_case, read_contact_coefficients, read_initial_world, work_files
from .scene import Scene


class Run:
    """What a runner works with: the scene, the run folder, run.json, the core's export of the
    case and the progress of the run."""

    def __init__(self, scene, out, record, info, progress):
        self.scene, self.out, self.record, self.info, self.progress = scene, out, record, info, progress


def run_scene(run):
    scene, out, record = run.scene, run.out, run.record
    c = scene.case
    total = int(math.ceil(c["duration"] / scene.dt - 1e-9))
    interval = c["output"]["interval"]
    every = max(1, int(round(interval / scene.dt))) if interval > 0 else total
    record.data.update(total_steps=total)
    index, step = 0, 0
    out.stage(scene, "t%04d" % index)
    index += 1
    while step < total:
        target = min(total, (step // every + 1) * every)
        out.run(scene, target - step, "scene")
        step = target
        if step % every == 0 and step != total:
            out.stage(scene, "t%04d" % index)
            index += 1
    out.stage(scene, "final")


def settle(run, phase, check_every=200):
    """The core's settle_phase: until the mean kinetic energy per particle is below
    deposition.ke_threshold, checked every 200 steps once deposition.min_time has passed, or
    until deposition.max_time; the outcome goes to run.json under deposition.<phase>."""
    scene, out, record, progress = run.scene, run.out, run.record, run.progress
    deposition = scene.case["deposition"]
    O = scene.O
    if phase in progress.done:
        return
    start = progress.vars.setdefault(phase, dict(time=O.time, step=O.iter))
    t0, s0 = start["time"], start["step"]
    while True:
        k = O.iter - s0
        if k > 0 and k % check_every == 0:
            ke = scene.mean_kinetic_energy()
            elapsed = O.time - t0
            if (ke < deposition["ke_threshold"] and elapsed >= deposition["min_time"]) or elapsed >= deposition["max_time"]:
                settled = ke < deposition["ke_threshold"] and elapsed >= deposition["min_time"]
                record.data.setdefault("deposition", {})[phase] = dict(
                    settled=settled, mean_kinetic_energy=ke, threshold=deposition["ke_threshold"],
                    time=O.time - t0, steps=k)
                record.write()
                progress.done.add(phase)
                if not settled:
                    sys.stderr.write("run_case.py: warning: %s did not settle: mean kinetic energy %.3g J per particle "
                                     "is above deposition.ke_threshold %.3g J after deposition.max_time %.3g s; "
                                     "recorded as settled: false\n" % (phase, ke, deposition["ke_threshold"],
                                                                        deposition["max_time"]))
                return
        out.run(scene, check_every - k % check_every, phase)


def run_spreading(run):
    """core/cases/spreading.cpp: inserted, settled (deposited), the front wall and the gap
    closure removed, the blade moving at V with stages every stage_spacing of travel, until no
    particle is ahead of the blade within ahead_window or at the maximum travel."""
    scene, out, record, progress = run.scene, run.out, run.record, run.progress
    c = scene.case
    O = scene.O
    sp, blade = c["spreading"], c["blade"]
    V = blade["speed"]
    if progress.first("inserted"):
        record.data["fine_particles"] = sum(1 for p in scene.particles if p["species"] == 1)
        out.stage(scene, "inserted")
    settle(run, "pile")
    if progress.first("deposited"):
        out.stage(scene, "deposited")
        if sp["stop_after_deposition"]:
            record.data["end_reason"] = "stop after deposition"
            return
        scene.remove_wall("front_wall")
        scene.remove_wall("gap_closure")
        scene.move_wall("blade", [V, 0.0, 0.0], O.time, O.time + sp["max_travel"] / V)
        progress.vars["blade"] = dict(time=O.time, step=O.iter, total=int(math.ceil(sp["max_travel"] / V / scene.dt)),
                                      next_stage=1)
    if sp["stop_after_deposition"]:
        return
    b = progress.vars["blade"]
    t_start, s0, total = b["time"], b["step"], b["total"]
    check_every = 100
    radius = np.array([p["radius"] for p in scene.particles])
    end_reason = "maximum travel"
    while True:
        s = O.iter - s0
        if s > 0 and (s % check_every == 0 or s >= total):
            travel = V * (O.time - t_start)
            while b["next_stage"] <= sp["stages"] and travel >= b["next_stage"] * sp["stage_spacing"]:
                out.stage(scene, "blade_%d" % b["next_stage"])
                b["next_stage"] += 1
            x = scene.positions()[:, 0]
            if not np.any((x > travel) & (x - radius < travel + sp["ahead_window"])):
                end_reason = "no particle ahead of the blade"
                break
            if s >= total:
                break
        out.run(scene, min(check_every - s % check_every, total - s) if s < total else 1, "spreading")
    travel = V * (O.time - t_start)
    record.data.update(end_reason=end_reason, blade_travel=travel)
    out.stage(scene, "final")
    sys.stderr.write("spreading: ended (%s) at blade travel %.4g m\n" % (end_reason, travel))


def run_repose(run):
    """core/cases/repose.cpp: inserted, settled in the cylinder (filled), the cylinder lifted at
    lift_speed until its bottom edge is one largest diameter above the column (lifted), removed,
    the heap settled (final)."""
    scene, out, record, progress = run.scene, run.out, run.record, run.progress
    c = scene.case
    O = scene.O
    if progress.first("inserted"):
        out.stage(scene, "inserted")
    settle(run, "fill")
    if progress.first("filled"):
        out.stage(scene, "filled")
        radius = np.array([p["radius"] for p in scene.particles])
        top = max(0.0, float(np.max(scene.positions()[:, 2] + radius)))
        lift = top + run.info["powder"]["d_max"]
        speed = c["cylinder"]["lift_speed"]
        scene.move_wall("cylinder", [0.0, 0.0, speed], O.time, O.time + lift / speed)
        record.data["lift_distance"] = lift
        progress.vars["lift_end"] = O.iter + int(math.ceil(lift / speed / scene.dt))
    out.run_to(scene, progress.vars["lift_end"], "lift")
    if progress.first("lifted"):
        out.stage(scene, "lifted")
        scene.remove_wall("cylinder")
    settle(run, "heap")
    out.stage(scene, "final")


def run_tapoff(run):
    """core/cases/adhesion.cpp (tap-off): the layer settles on the plate (settled); gravity off,
    the plate moves away at tap_speed for tap_time (final)."""
    scene, out, progress = run.scene, run.out, run.progress
    c = scene.case
    O = scene.O
    settle(run, "layer")
    if progress.first("settled"):
        out.stage(scene, "settled")
        scene.set_gravity([0.0, 0.0, 0.0])
        t = c["tapoff"]
        scene.move_wall("bed", [0.0, 0.0, -t["tap_speed"]], O.time, O.time + t["tap_time"])
        progress.vars["tap_end"] = O.iter + int(math.ceil(t["tap_time"] / scene.dt))
    out.run_to(scene, progress.vars["tap_end"], "tap")
    out.stage(scene, "final")


RUNNERS = dict(scene=run_scene, spreading=run_spreading, repose=run_repose, tapoff=run_tapoff)
CHECKPOINTED = ("spreading", "repose", "tapoff")


def escape_round(scene, out, escape_time):
    """core/cases/adhesion.cpp run_escape_round: after every step, a particle beyond the vdW
    range (Req/4 = r/4 for the bed) moving away has escaped (+1), one moving back has adhered
    (-1); until all are decided or escape.time has passed."""
    O = scene.O
    n = len(scene.particles)
    outcome = [0] * n
    decided = 0
    limit = int(math.ceil(escape_time / scene.dt))
    radius = [p["radius"] for p in scene.particles]
    ids = [p["id"] for p in scene.particles]
    s = 0
    while s < limit and decided < n:
        out.run(scene, 1, "escape")
        s += 1
        for k in range(n):
            if outcome[ids[k]] != 0:
                continue
            st = O.bodies[scene.particle_ids[k]].state
            gap = st.pos[2] - scene.shift[2] - radius[k]
            if gap > 0.25 * radius[k] and st.vel[2] > 0:
                outcome[ids[k]] = 1
                decided += 1
            elif st.vel[2] < 0:
                outcome[ids[k]] = -1
                decided += 1
    return outcome


def run_escape(info, case_file, binary, out, record, work_dir):
    """core/cases/adhesion.cpp run_escape: rounds of radii, each a new world (the core's
    escape_world for those radii, exported by `fineflow case` from the case file with
    escape.radii replaced, so positions, launch speeds and dt are the core's), refined between
    the largest adhering and the smallest escaping radius."""
    from yade import O
    c = info["canonical"]
    e = c["escape"]
    with open(case_file) as f:
        user_case = json.load(f)
    listed = user_case.get("escape", {}).get("radii")
    radii = sorted(c["escape"]["radii"])
    rounds, lo, hi = [], 0.0, 0.0
    scene = None
    for k in range(e["refine_rounds"] + 1):
        variant = json.loads(json.dumps(user_case))
        if k == 0 and listed is not None:
            # the listed radii as given (units, digits), in ascending order as the core runs them
            order = sorted(range(len(listed)), key=lambda i: c["escape"]["radii"][i])
            variant["escape"]["radii"] = [listed[i] for i in order]
        elif k > 0:
            variant.setdefault("escape", {})["radii"] = radii
        round_file = os.path.join(work_dir, "escape_round_%d.json" % k)
        with open(round_file, "w") as f:
            json.dump(variant, f)
        world_file, coefficients_file = work_files(work_dir, "escape_round_%d" % k)
        round_info = export_case(binary, round_file, world_file, coefficients_file)
        if k > 0:
            O.reset()
        scene = Scene(round_info, read_initial_world(round_info), read_contact_coefficients(coefficients_file))
        scene.build()
        if k == 0:
            record.data.update(dt=scene.dt, dt_critical=round_info["dt_critical"], particles=len(scene.particles))
        radii = [p["radius"] for p in scene.particles]
        outcome = escape_round(scene, out, e["time"])
        rounds.append([dict(radius=r, outcome="escaped" if o > 0 else "adhered" if o < 0 else "undecided")
                       for r, o in zip(radii, outcome)])
        out.stage(scene, "round_%d" % k)
        for r, o in zip(radii, outcome):
            if o < 0:
                lo = max(lo, r)
            if o > 0:
                hi = r if hi == 0.0 else min(hi, r)
        record.data["escape"] = dict(rounds=rounds, bracket=[lo, hi])
        record.write()
        if not (lo > 0.0 and hi > lo):
            sys.stderr.write("escape test: no bracket after round %d (all radii %s); refinement stops\n"
                             % (k, "adhered" if lo > 0.0 else "escaped"))
            break
        if k == e["refine_rounds"]:
            break
        m = e["radii_per_round"]
        radii = [lo + (hi - lo) * i / (m + 1) for i in range(1, m + 1)]
    out.stage(scene, "final")
    return scene
