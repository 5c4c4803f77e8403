"""What a study costs before it runs: the estimate of each run's wall time, and the Slurm time
limit a job of it asks for (docs/pipeline.md, "What a study costs"; docs/cluster.md).

`fineflow case` gives each phase's step budget (`planned_steps_by_phase`: a settling phase stops
earlier once at rest, a spreading once no particle is ahead of the blade). The estimate counts of
each budget the share that runs use, times the particles, over the throughput runs reach; both are
measured on the finished runs kept under data/reference/ (`calibrate`; `python3 -m pipeline.cost`
prints them). A phase no kept run measures counts at its whole budget: that part is an upper bound,
and the estimate says how much of it there is. A Slurm time limit is sized on the whole budget."""
from __future__ import annotations

import math
import sys
from pathlib import Path

from fineflow_formats.run_folder import read_json

# The share of a phase's step budget that runs use, by (model profile, phase): the kept runs'
# steps in the phase over their budgets, each weighted by its particles (so that the kept runs'
# particle-steps come out whole). Measured by calibrate() on data/reference/ (paper_scale,
# variants: the paper profile; crosscode: yade_viscel), 2026-12-22.
BUDGET_SHARE = {("paper", "deposition"): 0.106, ("paper", "spreading"): 0.375,
                ("yade_viscel", "deposition"): 0.117, ("yade_viscel", "spreading"): 0.880}
# Phases that settle by the rule a spreading case's deposition settles by (at rest after
# deposition.min_time, at most deposition.max_time): no kept run measures them, so they take the
# measured share of that deposition (an upper bound for a layer on a plate, which settles sooner).
SETTLING_AS_DEPOSITION = ("fill", "heap", "layer")
# Particle-steps per second per core the kept runs reached (their particle-steps over their
# compute seconds times threads), by (solver, profile): the core one thread each with another run
# on the other core, as the main job runs; YADE on the cross-code runs. Measured by calibrate().
MEASURED_THROUGHPUT = {("core", "paper"): 1.01e7, ("core", "yade_viscel"): 1.15e7,
                       ("yade", "yade_viscel"): 1.0e6}

# Particle-steps per second per core a Slurm job is sized by (docs/cluster.md, "Cost"): the core
# on the paper-scale cases, YADE on the cross-code cases (yade_cases/README.md). The paper profile
# in YADE runs its dashpots and vdW in Python engines: 1.4e5 per CPU second on the dense quick
# pile, 4e5-1e6 while a pile falls; sized at the dense figure with a margin.
THROUGHPUT_PER_CORE = {("core", None): 2.5e6, ("yade", "paper"): 1e5, ("yade", "yade_viscel"): 5e5}
TIME_MARGIN = 1.5          # the time limit is the estimate times this ...
MIN_TIME_MINUTES = 10      # ... and never shorter than this (start-up, packing, metrics)
# time limits are rounded up to one of these (minutes), so the cases of a study share a few
# job arrays instead of one per case; beyond the last, to whole days
TIME_BUCKETS_MINUTES = (10, 15, 20, 30, 45, 60, 90, 120, 180, 240, 360, 480, 720, 960, 1440)


def throughput(solver: str, profile: str | None, override: float | None = None) -> float:
    """Particle-steps/s per core a Slurm job of `solver` on a case of `profile` is sized by."""
    if override is not None:
        return override
    if solver == "core":
        return THROUGHPUT_PER_CORE[("core", None)]
    return THROUGHPUT_PER_CORE[("yade", profile if profile == "yade_viscel" else "paper")]


def measured_throughput(solver: str, profile: str | None, override: float | None = None) -> float:
    """Particle-steps/s per core the estimate of a run's wall time uses: the kept runs' (by
    profile; a profile they do not measure takes the paper profile's, or for YADE the sizing)."""
    if override is not None:
        return override
    key = (solver, profile if profile == "yade_viscel" else "paper")
    if key in MEASURED_THROUGHPUT:
        return MEASURED_THROUGHPUT[key]
    return MEASURED_THROUGHPUT.get((solver, "paper")) or throughput(solver, profile)


def budget_share(profile: str | None, phase: str) -> float | None:
    """The share of `phase`'s budget runs use; None when no kept run measures it."""
    profile = profile if profile == "yade_viscel" else "paper"
    if phase in SETTLING_AS_DEPOSITION:
        phase = "deposition"
    return BUDGET_SHARE.get((profile, phase))


def expected_particle_steps(phases: dict | None, particles: int | None, profile: str | None
                            ) -> tuple[float, float] | None:
    """(expected particle-steps, the part of them counted at a whole budget) of a run whose
    phases have the step budgets `phases`; None without them."""
    if not phases or not particles:
        return None
    expected = unmeasured = 0.0
    for phase, steps in phases.items():
        share = budget_share(profile, phase)
        part = particles * steps * (1.0 if share is None else share)
        expected += part
        if share is None:
            unmeasured += part
    return expected, unmeasured


def estimate_seconds(phases: dict | None, particles: int | None, profile: str | None, solver: str,
                     cores: int, override: float | None = None) -> tuple[float, float] | None:
    """(wall seconds, the part of them at a whole budget) of a run on `cores` cores; None
    without its phases. `override`: particle-steps/s per core instead of the measured ones."""
    expected = expected_particle_steps(phases, particles, profile)
    if expected is None:
        return None
    rate = measured_throughput(solver, profile, override) * max(1, cores)
    return expected[0] / rate, expected[1] / rate


def wall_seconds(particle_steps: float, per_core: float, cores: int) -> float:
    """The wall time of `particle_steps` on `cores` cores (taken as scaling linearly)."""
    return particle_steps / (per_core * cores)


def time_limit_minutes(estimate_seconds: float) -> int:
    """The Slurm time limit for a run estimated at `estimate_seconds`: with the margin, at least
    the minimum, rounded up to a bucket."""
    minutes = max(MIN_TIME_MINUTES, math.ceil(TIME_MARGIN * estimate_seconds / 60.0))
    for bucket in TIME_BUCKETS_MINUTES:
        if minutes <= bucket:
            return bucket
    return 1440 * math.ceil(minutes / 1440)


def sbatch_time(minutes: int) -> str:
    """Minutes as sbatch's --time (days-hours:minutes:seconds)."""
    days, rest = divmod(minutes, 1440)
    return f"{days}-{rest // 60:02d}:{rest % 60:02d}:00"


def format_duration(seconds: float | None) -> str:
    if seconds is None:
        return "?"
    if seconds >= 3600:
        return f"{seconds / 3600:.1f} h"
    if seconds >= 60:
        return f"{seconds / 60:.0f} min"
    return f"{seconds:.0f} s"


# -- calibration on the kept runs ------------------------------------------------------------------
KEPT_RUNS = Path(__file__).resolve().parent.parent / "data" / "reference"


def whole_record(run: dict) -> bool:
    """Whether a run.json counts the whole run: completed, and not resumed, or resumed with the
    totals over its segments (an older resumed record counts its last segment only: the core's
    without `segments`, YADE's without `wall_seconds_before_resume`)."""
    if run.get("status") != "completed":
        return False
    if run.get("resumed_from_step") and not run.get("segments"):
        return False
    return not run.get("resumed") or "wall_seconds_before_resume" in run


def steps_used(run: dict, phases: dict) -> dict | None:
    """The steps a run took in each phase of `phases`: its settling phases from run.json's
    `deposition` (a spreading case's pile settles in its `deposition` phase), the one phase left
    the rest of its steps; None when that cannot be told."""
    settled = {("deposition" if name == "pile" else name): entry.get("steps")
               for name, entry in (run.get("deposition") or {}).items() if isinstance(entry, dict)}
    used = {p: settled[p] for p in phases if p in settled and isinstance(settled[p], int)}
    rest = [p for p in phases if p not in used]
    if len(rest) > 1 or not isinstance(run.get("steps"), int):
        return None
    if rest:
        used[rest[0]] = run["steps"] - sum(used.values())
    return used


def kept_runs(fineflow, root: Path = KEPT_RUNS) -> list[dict]:
    """The kept runs with a whole record: {set, name, solver, profile, particles, threads,
    phases (budgets, from `fineflow case` of its case.json), used (steps by phase), wall_seconds,
    compute_seconds}. `fineflow`: a pipeline.solvers.Fineflow."""
    out = []
    for run_json in sorted(root.glob("*/*/run.json")):
        run = read_json(run_json)
        if not whole_record(run) or not isinstance(run.get("particles"), int):
            continue
        info = fineflow.case_info(run_json.parent / "case.json")
        phases = info.get("planned_steps_by_phase") or {}
        used = steps_used(run, phases)
        if not used:
            continue
        out.append({"set": run_json.parent.parent.name, "name": run_json.parent.name, "solver": run.get("solver"),
                    "profile": (info.get("canonical", {}).get("model", {}).get("profile")),
                    "particles": run["particles"], "threads": int(run.get("threads") or 1), "phases": phases,
                    "used": used, "wall_seconds": float(run["wall_seconds"]),
                    "compute_seconds": float(run.get("compute_seconds") or run["wall_seconds"])})
    return [r for r in out if not shared_core(r, out)]


# A kept run below this fraction of its peers' median throughput (the same solver and profile)
# shared its core with other work (a low-priority run beside builds): its wall time measures the
# host's load, not the code, so it calibrates nothing. Its results are kept all the same.
SHARED_CORE_FRACTION = 1 / 3


def _rate(r: dict) -> float:
    return r["particles"] * sum(r["used"].values()) / (r["compute_seconds"] * r["threads"])


def _profile_group(r: dict) -> str:
    return r["profile"] if r["profile"] == "yade_viscel" else "paper"


def shared_core(run: dict, runs: list[dict]) -> bool:
    """Whether `run` ran far below the median throughput of its peers in `runs`."""
    peers = sorted(_rate(r) for r in runs if r["solver"] == run["solver"] and _profile_group(r) == _profile_group(run))
    return _rate(run) < SHARED_CORE_FRACTION * peers[len(peers) // 2]


def calibrate(runs: list[dict]) -> dict:
    """From kept runs (kept_runs()): {"share": {(profile, phase): share}, "throughput":
    {(solver, profile): particle-steps/s per core}}. A share is of the runs of every solver (both
    stop by the same rules)."""
    used, budget, ps, core_seconds = {}, {}, {}, {}
    for r in runs:
        profile = _profile_group(r)
        for phase, steps in r["phases"].items():
            key = (profile, phase)
            used[key] = used.get(key, 0.0) + r["particles"] * r["used"][phase]
            budget[key] = budget.get(key, 0.0) + r["particles"] * steps
        key = (r["solver"], profile)
        ps[key] = ps.get(key, 0.0) + r["particles"] * sum(r["used"].values())
        core_seconds[key] = core_seconds.get(key, 0.0) + r["compute_seconds"] * r["threads"]
    return {"share": {k: used[k] / budget[k] for k in used if budget[k] > 0},
            "throughput": {k: ps[k] / core_seconds[k] for k in ps if core_seconds[k] > 0}}


def estimate_kept(run: dict) -> float:
    """This module's estimate of a kept run's wall time (from its budgets, as for a study's run)."""
    return estimate_seconds(run["phases"], run["particles"], run["profile"], run["solver"], run["threads"])[0]


def main(argv: list[str]) -> int:
    """python3 -m pipeline.cost [FINEFLOW]: the calibration the kept runs give, and each kept set's
    measured wall time beside this module's estimate of it."""
    from .solvers import Fineflow
    runs = kept_runs(Fineflow(argv[0] if argv else None))
    c = calibrate(runs)
    print(f"{len(runs)} kept runs with a whole record under {KEPT_RUNS}")
    for (profile, phase), share in sorted(c["share"].items()):
        print(f"  share of the {phase} budget used ({profile}): {share:.3f}  (BUDGET_SHARE: "
              f"{BUDGET_SHARE.get((profile, phase))})")
    for (solver, profile), rate in sorted(c["throughput"].items()):
        print(f"  {solver} throughput ({profile}): {rate:.3g} particle-steps/s per core  (MEASURED_THROUGHPUT: "
              f"{MEASURED_THROUGHPUT.get((solver, profile))})")
    for kept in sorted({r["set"] for r in runs}):
        rs = [r for r in runs if r["set"] == kept]
        measured, estimate = sum(r["wall_seconds"] for r in rs), sum(estimate_kept(r) for r in rs)
        within = sum(abs(estimate_kept(r) / r["wall_seconds"] - 1) <= 0.3 for r in rs)
        print(f"  {kept}: {len(rs)} runs, measured {format_duration(measured)}, estimated {format_duration(estimate)} "
              f"({estimate / measured - 1:+.0%}); {within} of the runs within 30% each")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
