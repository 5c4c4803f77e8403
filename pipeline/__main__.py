"""python3 -m pipeline {study, status, report, drift, drift-reference, compare, variants, keep}: docs/pipeline.md."""
from __future__ import annotations

import argparse
import json
import os
import shlex
import sys
from pathlib import Path

from fineflow_formats.run_folder import read_json, read_run

# report, drift and compare load scipy and matplotlib: imported where used, so a study starts fast
from . import cost, overrides, sweep_file
from .runner import Job, Options, Runner, link_labels, runner_alive, last_progress
from .solvers import CommandError, Fineflow, source_code_version
from .sweeps import STUDIES, STUDY_OPTIONAL_SWEEPS, STUDY_SWEEPS


def _only(values: list[str] | None) -> list[str] | None:
    if not values:
        return None
    out = []
    for v in values:
        out += [s for s in v.split(",") if s]
    return out


def write_case_files(specs, case_dir: Path) -> dict[str, Path]:
    """One JSON per case; rewritten only when its content changed."""
    case_dir.mkdir(parents=True, exist_ok=True)
    files = {}
    for spec in specs:
        path = case_dir / f"{spec.label}.json"
        text = json.dumps(spec.document, indent=2, sort_keys=True) + "\n"
        if not path.exists() or path.read_text() != text:
            path.write_text(text)
        files[spec.label] = path
    return files


def plan(args, ff: Fineflow, out=sys.stderr) -> tuple[list[Job], str, str | None]:
    """The study's jobs, its name, and the binary's code version if `fineflow case` gives it."""
    sweep = None
    if sweep_file.is_sweep_file(args.study):
        sweep = sweep_file.read(Path(args.study))
        specs = sweep_file.cases(sweep, args.scale, args.seeds, _only(args.only))
        name = sweep_file.study_name(sweep, specs)
    elif args.study in STUDIES:
        specs = STUDIES[args.study](args.scale or "quick", args.seeds, _only(args.only))
        name = f"{args.study}-{args.scale or 'quick'}"
    else:
        raise ValueError(f"study: is {args.study!r}, allowed {', '.join(sorted(STUDIES))} or a sweep file (FILE.json)")
    keys = overrides.parse_sets(args.set)
    specs = overrides.apply(specs, keys)
    runs = Path(args.runs)
    files = write_case_files(specs, runs / "cases")
    solvers = ["core", "yade"] if args.solver == "both" else [args.solver]
    jobs, invalid = [], []
    binary_version = None
    for spec in specs:
        try:
            answer = ff.case_info(files[spec.label])
            case_id = answer["case_id"]
            binary_version = answer.get("code_version", binary_version)
        except CommandError as e:
            invalid.append((spec, str(e)))
            case_id, answer = None, {}
        for solver in solvers:
            run_dir = runs / (case_id or f"invalid-{spec.label}") / solver
            job = Job(spec, solver, files[spec.label], case_id or "", run_dir, run_dir.with_name(solver + ".log"),
                      particles=answer.get("particles"), planned_steps=answer.get("planned_steps"),
                      particle_steps=answer.get("particle_steps"), phase_steps=answer.get("planned_steps_by_phase"),
                      profile=answer.get("canonical", {}).get("model", {}).get("profile"))
            if case_id is None:
                job.status, job.error = "failed", f"invalid case file: {dict(invalid)[spec]}"
            jobs.append(job)
    for spec, error in invalid:
        key = overrides.refusal(error, keys)
        if key is not None:  # the same for every case: the study is refused, not each case failed
            for path in files.values():
                path.unlink(missing_ok=True)  # named by the keys' tag: no other study's
            what = error[error.index("$." + key):]
            raise overrides.OverrideError(f"--set {key}={overrides.describe({key: keys[key]}).split('=', 1)[1]}: "
                                          f"refused by fineflow case: {what}")
        if sweep is not None:  # the user's file is wrong: refused as a case file is, naming where
            files[spec.label].unlink(missing_ok=True)
            raise sweep_file.SweepFileError(sweep_file.refusal(Path(args.study), sweep, spec.value, error))
        print(f"pipeline: {spec.label}: {error}", file=out)
    return jobs, name + (f"-{overrides.tag(keys)}" if keys else ""), binary_version


def compares_with_paper(study: str | None) -> bool:
    """A report on the paper study or the main job's (its headline points), or on every run,
    compares with the paper and draws its figures; one on another study (`crosscode-quick`: not
    the paper's cases) does not."""
    return study is None or study.split("-")[0] in ("paper", "main")


def _slurm_options(args):
    from .slurm import SlurmOptions
    extra = []
    for text in args.sbatch_arg or []:
        extra += shlex.split(text)
    return SlurmOptions(partition=args.partition, account=args.account, time=args.time,
                        cpus_per_task=args.cpus_per_task, sbatch_args=extra, throughput=args.throughput,
                        poll_seconds=args.poll_seconds, checkpoint_interval=args.checkpoint_interval)


def cost_table(jobs: list[Job], args, threads: int, runner) -> str:
    """Every run with its particle-steps at most (every phase at its step budget) and its
    estimated wall time on the chosen executor (pipeline/cost.py); a run complete already (in its
    run folder, or in the database) is marked done with the wall time it took and not counted.
    The last line is the total of what is left."""
    slurm = args.executor == "slurm"
    cores = args.cpus_per_task if slurm else threads
    where = f"{'slurm' if slurm else 'local'}, {cores} cpu(s)"
    header = (f"{'case id':16}  {'solver':6}  {'label':34}  {'particles':>9}  {'planned steps':>13}  "
              f"{'particle-steps':>14}  {'est. wall (' + where + ')':>26}" + ("  time limit" if slurm else ""))
    lines = [header]
    total_ps, core_seconds, unmeasured, unknown, done, done_wall = 0.0, 0.0, 0.0, 0, 0, 0.0
    left = []
    for j in jobs:
        complete = j.status != "failed" and (runner.completed_here(j) or
                                             (not j.run_dir.exists() and runner.completed_in_db(j)))
        estimate = cost.estimate_seconds(j.phase_steps, j.particles, j.profile, j.solver, cores, args.throughput)
        if complete:
            done += 1
            took = (read_run(j.run_dir, required=False) or {}).get("wall_seconds")
            done_wall += took or 0.0
            wall_text = f"done ({cost.format_duration(took)})" if took is not None else "done"
        elif estimate is not None:
            total_ps += j.particle_steps or 0.0
            core_seconds += estimate[0] * cores
            unmeasured += estimate[1]
            left.append(estimate[0])
            wall_text = cost.format_duration(estimate[0]) + ("*" if estimate[1] > 0.5 * estimate[0] else "")
        else:
            unknown += 1
            wall_text = "?"
        limit = ""
        if slurm and j.status != "failed":
            limit = runner.executor.time_limit(j)
        lines.append(f"{j.case_id or '-':16}  {j.solver:6}  {j.spec.label:34}  {j.particles if j.particles is not None else '?':>9}  "
                     f"{j.planned_steps if j.planned_steps is not None else '?':>13}  "
                     f"{f'{j.particle_steps:.3g}' if j.particle_steps is not None else '?':>14}  "
                     f"{wall_text:>26}" + (f"  {limit}" if slurm else ""))
    wall_left = max(sum(left) / max(1, args.workers), max(left, default=0.0))
    wall_text = ("" if slurm else f", about {cost.format_duration(wall_left)} of wall time on {args.workers} worker(s)")
    lines.append(f"total: {len(jobs)} runs, {done} done ({cost.format_duration(done_wall)} of wall time), "
                 f"{len(jobs) - done} left: {total_ps:.3g} particle-steps at most, {core_seconds / 3600:.3g} core-hours "
                 f"estimated{wall_text}" + (f" ({unknown} runs without an estimate)" if unknown else "")
                 + f"; estimated from the kept runs' throughput and share of each phase's budget (pipeline/cost.py), "
                 f"{unmeasured / max(1.0, sum(left)):.0%} of it phases no kept run measures, at their whole budget (*: most of a run)")
    return "\n".join(lines)


def cmd_study(args) -> int:
    ff = Fineflow(args.fineflow)
    try:
        jobs, study, binary_version = plan(args, ff)
    except ValueError as e:
        print(f"pipeline: error: {e}", file=sys.stderr)
        return 2
    source_version = source_code_version()
    code_version = args.code_version or binary_version or source_version
    if not args.code_version and binary_version and source_version != "unknown" and binary_version != source_version:
        print(f"pipeline: warning: {ff.path} was built from {binary_version}, the source tree is {source_version}: "
              f"the runs will be of {binary_version} (rebuild to run the current code)", file=sys.stderr)
    threads = args.threads or max(1, (os.cpu_count() or 1) // args.workers)
    slurm_options = _slurm_options(args) if args.executor == "slurm" else None
    if slurm_options and not args.dry_run:
        from .slurm import check_available
        reason = check_available()
        if reason:
            print(f"pipeline: error: --executor slurm: {reason}", file=sys.stderr)
            return 2
    keys = overrides.parse_sets(args.set)
    options = Options(runs=Path(args.runs), db=Path(args.db), study=study, workers=args.workers, threads=threads,
                      code_version=code_version, retry_failed=not args.skip_failed,
                      progress_seconds=args.progress_seconds, yade=args.yade, case_keys=keys)
    if slurm_options:
        from .slurm import SlurmExecutor
        executor = SlurmExecutor(slurm_options)
    else:
        from .local import LocalPool
        executor = LocalPool()
    runner = Runner(ff, options, executor)
    try:
        table = cost_table(jobs, args, threads, runner)
    except ValueError as e:
        print(f"pipeline: error: {e}", file=sys.stderr)
        return 2
    if args.dry_run:
        print(table)
        return 0
    how = (f"Slurm job arrays of {slurm_options.cpus_per_task} cpu(s) per run" if slurm_options
           else f"{args.workers} worker(s) x {threads} thread(s)")
    print(f"pipeline: study {study}: {len(jobs)} runs ({args.solver}), {how}, "
          f"code version {code_version}, database {args.db}, run folders under {args.runs}", file=sys.stderr)
    if keys:
        print(f"pipeline: every case with {overrides.describe(keys)} (--set)", file=sys.stderr)
    print(table.splitlines()[-1], file=sys.stderr)
    link_labels(jobs, Path(args.runs))
    try:
        runner.run([j for j in jobs])
    except CommandError as e:  # the Slurm executor refuses to start (pipeline/slurm.py)
        print(f"pipeline: error: {e}", file=sys.stderr)
        return 2
    if runner.stopping:
        print("pipeline: interrupted; run the same command again to resume", file=sys.stderr)
        return 130
    failed = [j for j in jobs if j.status == "failed"]
    done = sum(j.status == "done" for j in jobs)
    reused = sum(j.status == "reused" for j in jobs)
    print(f"pipeline: study {study} finished: {done} ran, {reused} already complete, {len(failed)} failed", file=sys.stderr)
    for j in failed:
        print(f"  FAILED {j.key} ({j.case_id or 'no case id'}): {j.error}", file=sys.stderr)
    if not args.no_report:
        from . import compare as compare_mod
        from . import report as report_mod
        if not Path(args.db).exists():
            print(f"pipeline: no database at {args.db} (nothing was ingested): no report", file=sys.stderr)
        else:
            failures = [{"label": j.spec.label, "case_id": j.case_id, "solver": j.solver, "error": j.error} for j in failed]
            solver = "yade" if args.solver == "yade" else "core"
            index = report_mod.build(Path(args.db), Path(args.report), study=study, solver=solver,
                                     code_version=code_version, pipeline_failures=failures,
                                     paper_comparison=compares_with_paper(study), case_keys=keys)
            print(f"pipeline: report {index} (and {Path(args.report) / 'report.md'})", file=sys.stderr)
            if args.solver == "both":
                rows, speed = compare_mod.compare(Path(args.db), code_version=code_version)
                print(f"pipeline: core vs YADE: {compare_mod.write_outputs(rows, speed, Path(args.report))}", file=sys.stderr)
    return 1 if failed else 0


def _first_line(text: str | None) -> str:
    return (text or "").strip().splitlines()[0] if (text or "").strip() else ""


def _estimate(job: dict) -> float | None:
    """A study record's job's estimated wall time (pipeline/cost.py): from its phases' budgets,
    or, in a record written before they were kept, every phase at its whole budget."""
    threads = max(1, int(job.get("threads") or 1))
    solver = job.get("solver", "core")
    e = cost.estimate_seconds(job.get("phase_steps"), job.get("particles"), job.get("profile"), solver, threads)
    if e is not None:
        return e[0]
    if job.get("particle_steps") is not None:
        return cost.wall_seconds(job["particle_steps"], cost.measured_throughput(solver, job.get("profile")), threads)
    return None


def status_lines(record: dict, path: Path) -> list[str]:
    """A study record (RUNS/studies/<study>.json) as `pipeline status` prints it: a summary, then
    its jobs grouped as done, failed (the first line of the error), running (its progress) and
    left, each with its cost: the wall time it took, or the estimate of what it takes."""
    current = record.get("code_version")
    groups = {"done": [], "failed": [], "running": [], "left": []}
    for j in record.get("jobs", []):
        status = j.get("status")
        stale = j.get("code_version") not in (None, current)
        version = f" [code version {j.get('code_version')}]" if stale else ""
        wall = cost.format_duration(j.get("wall_seconds")) if j.get("wall_seconds") is not None else None
        estimate = _estimate(j)
        guess = f"est. {cost.format_duration(estimate)}" if estimate is not None else "no estimate"
        if status in ("done", "reused"):
            group, what = "done", f"{wall or '?'} wall" + (" (reused: complete before this invocation)" if status == "reused" else "")
        elif status == "failed":
            group, what = "failed", f"{wall + ' wall' if wall else 'not run'}: {_first_line(j.get('error')) or 'no error recorded'}"
        elif status == "running" and (j.get("slurm") or runner_alive(j) is not False):
            progress = last_progress(Path(j["log"])) if j.get("log") else ""
            since = f"since {j['started']}" if j.get("started") else "running"
            group, what = "running", f"{since}{', ' + progress if progress else ''}; {guess}"
        else:  # pending, or running under a pipeline that is gone
            interrupted = " (interrupted: its pipeline is gone)" if status == "running" else ""
            steps = f" ({j['particle_steps']:.3g} particle-steps)" if j.get("particle_steps") is not None else ""
            group, what = "left", f"{guess}{steps}{interrupted}"
        groups[group].append(f"  {group:7}  {j.get('label', '?'):40} {j.get('solver', '?'):5} {j.get('case_id') or '-':16}  {what}{version}")
    left_cost = sum(_estimate(j) or 0.0 for j in record.get("jobs", []) if j.get("status") in ("pending", "running"))
    done_wall = sum(j.get("wall_seconds") or 0.0 for j in record.get("jobs", []) if j.get("status") in ("done", "failed"))
    lines = [f"study {record.get('study', path.stem)} ({path}; updated {record.get('updated', '?')}, code version {current})",
             "  " + ", ".join(f"{len(v)} {k}" for k, v in groups.items()) + f" of {len(record.get('jobs', []))} jobs; "
             f"{cost.format_duration(done_wall)} of wall time run, about {cost.format_duration(left_cost)} left "
             "(one after another; estimates: pipeline/cost.py)"]
    for k in groups:
        lines += groups[k]
    return lines


def cmd_status(args) -> int:
    folder = Path(args.runs) / "studies"
    paths = [folder / f"{args.study}.json"] if args.study else sorted(folder.glob("*.json"))
    if not paths:
        print(f"pipeline status: no study record under {folder} (run `python3 -m pipeline study ... --runs {args.runs}`)",
              file=sys.stderr)
        return 1
    for path in paths:
        record = read_json(path, required=False)
        if record is None:
            print(f"pipeline status: {path}: no study record there (or not JSON)", file=sys.stderr)
            return 1
        print("\n".join(status_lines(record, path)))
    return 0


def cmd_report(args) -> int:
    from . import report as report_mod
    state = read_json(Path(args.runs) / "studies" / f"{args.study}.json", required=False) if args.study else None
    failures = [j for j in (state or {}).get("jobs", []) if j.get("status") == "failed"]
    index = report_mod.build(Path(args.db), Path(args.out), study=args.study, solver=args.solver,
                             code_version=args.code_version, pipeline_failures=failures,
                             paper_comparison=compares_with_paper(args.study),
                             case_keys=(state or {}).get("case_keys") or {})
    print(index)
    return 0


def cmd_drift(args) -> int:
    from . import drift as drift_mod
    if args.reference:
        if args.base or args.head:
            print("pipeline drift: error: --reference compares with a stored reference: give it without --base/--head",
                  file=sys.stderr)
            return 2
        return drift_against_reference(args)
    if not (args.base and args.head):
        print("pipeline drift: error: give --base and --head (two code versions in the database), or --reference DIR",
              file=sys.stderr)
        return 2
    try:
        config = drift_mod.load_tolerances(args.tolerances)
        base = drift_mod.resolve_version(Path(args.db), args.base)
        head = drift_mod.resolve_version(Path(args.db), args.head)
    except (drift_mod.DriftError, FileNotFoundError) as e:
        print(f"pipeline drift: error: {e}", file=sys.stderr)
        return 2
    rows = drift_mod.drift_rows(Path(args.db), base, head, config)
    paths = drift_mod.write_outputs(rows, Path(args.db), base, head, Path(args.out))
    flagged = [r for r in rows if r.flagged]
    print(f"drift {base} -> {head}: {len({r.case_id for r in rows})} cases under both, {len(rows)} metric values, "
          f"{len(flagged)} flagged")
    width = max([len(r.point) for r in flagged] + [5])
    for r in flagged:
        print(f"  FLAGGED {r.point:{width}} seed {r.seed} {r.metric}@{r.stage}: {r.base} -> {r.head} "
              f"({r.reason})")
    print("outputs: " + ", ".join(map(str, paths)))
    if not rows:
        print("no case was run under both versions", file=sys.stderr)
    return 1 if flagged else 0


def drift_against_reference(args) -> int:
    from . import drift as drift_mod
    from . import reference as ref_mod
    if not Path(args.db).exists():
        print(f"pipeline drift: error: --db: {args.db} does not exist", file=sys.stderr)
        return 2
    try:
        config = drift_mod.load_tolerances(args.tolerances)
        doc = ref_mod.read_reference(Path(args.reference))
    except (drift_mod.DriftError, ref_mod.ReferenceError) as e:
        print(f"pipeline drift: error: {e}", file=sys.stderr)
        return 2
    rows, warnings = ref_mod.gate(doc, Path(args.db), config, code_version=args.code_version, study=args.study)
    path = ref_mod.write_gate(rows, warnings, doc, Path(args.db), Path(args.out))
    flagged = [r for r in rows if r.flagged]
    print(f"drift against the reference of {doc['code_version']}: {len(rows)} metric tests, {len(flagged)} flagged")
    for r in flagged:
        print(f"  FLAGGED {r.sweep} {r.metric}: {r.reason} (mean z {r.mean_z}, bound {r.mean_bound}; "
              f"max |z| {r.max_z}, bound {r.max_bound})")
    for w in warnings:
        print(f"  warning: {w}")
    print(f"outputs: {path}")
    if not rows:
        print("pipeline drift: no run of the database matches a reference point", file=sys.stderr)
        return 1
    return 1 if flagged else 0


def cmd_drift_reference(args) -> int:
    from . import reference as ref_mod
    if not Path(args.db).exists():
        print(f"pipeline drift-reference: error: --db: {args.db} does not exist", file=sys.stderr)
        return 2
    try:
        doc = ref_mod.build_reference(Path(args.db), args.study, args.code_version, min_seeds=args.min_seeds,
                                      why=args.why)
    except ref_mod.ReferenceError as e:
        print(f"pipeline drift-reference: error: {e}", file=sys.stderr)
        return 2
    path = ref_mod.write_reference(doc, Path(args.out))
    print(f"{path}: {len(doc['points'])} points of code version {doc['code_version']}")
    return 0


def cmd_compare(args) -> int:
    from . import compare as compare_mod
    from . import drift as drift_mod
    if args.db is None and not args.kept:
        print("pipeline compare: error: give --db, --kept DIR, or both", file=sys.stderr)
        return 2
    try:
        rows, speed = compare_mod.compare(None if args.db is None else Path(args.db), code_version=args.code_version,
                                          kept=tuple(args.kept or ()))
    except (drift_mod.DriftError, FileNotFoundError, ValueError) as e:
        print(f"pipeline compare: error: {e}", file=sys.stderr)
        return 2
    path = compare_mod.write_outputs(rows, speed, Path(args.out))
    print(path.read_text())
    return 0


def cmd_variants(args) -> int:
    from . import kept_runs
    from . import db as results
    from . import variants
    runs = []
    try:
        if args.db is not None:
            if not Path(args.db).exists():
                print(f"pipeline variants: error: --db: {args.db} does not exist", file=sys.stderr)
                return 2
            runs += results.load_runs(Path(args.db), status="completed")
        for directory in args.kept or [kept_runs.REFERENCE_ROOT / "variants"]:
            runs += kept_runs.load(Path(directory))
    except ValueError as e:
        print(f"pipeline variants: error: {e}", file=sys.stderr)
        return 2
    base, rows = variants.variant_rows(runs, args.scale)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    md = "\n".join(variants.table_markdown(base, rows, args.scale)) + "\n"
    (out / "variants.md").write_text(md)
    figures = variants.process_window_figure(runs, args.scale, out)
    print(md + "".join(f"figure: {p}\n" for p in figures), end="")
    return 0


def cmd_keep(args) -> int:
    from . import kept_runs
    state = read_json(Path(args.runs) / "studies" / f"{args.study}.json", required=False)
    if state is None:
        print(f"pipeline keep: error: no study record {Path(args.runs) / 'studies' / (args.study + '.json')}", file=sys.stderr)
        return 2
    only = _only(args.only)
    kept = 0
    for job in state.get("jobs", []):
        if job.get("status") not in ("done", "reused") or (only and job.get("sweep") not in only):
            continue
        name = job["label"] if job["solver"] == "core" else f"{job['label']}-{job['solver']}"
        try:
            kept_runs.keep(Path(job["run_dir"]), Path(args.into), name)
            kept += 1
        except ValueError as e:
            print(f"pipeline keep: skipped {name}: {e}", file=sys.stderr)
    print(f"pipeline keep: {kept} runs kept in {args.into}")
    return 0


METAVARS = {"db": "FILE", "runs": "DIR", "report": "DIR", "out": "DIR", "into": "DIR", "tolerances": "FILE",
            "code_version": "V", "base": "REV", "head": "REV", "study": "NAME", "seeds": "N", "workers": "N",
            "threads": "T", "min_seeds": "N", "why": "TEXT", "fineflow": "PATH", "yade": "CMD", "time": "T",
            "partition": "P", "account": "A", "cpus_per_task": "N", "throughput": "PS", "progress_seconds": "S",
            "poll_seconds": "S", "checkpoint_interval": "S"}


def build_parser() -> argparse.ArgumentParser:
    """Every command and option, each with what it does and its default."""
    p = argparse.ArgumentParser(prog="python3 -m pipeline", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)

    s = sub.add_parser("study", help="expand a study's sweeps, run them, ingest, draw and report",
                       description="Expand a study's sweeps into case files, run them (resumable: run the same command "
                                   "again), ingest every run into the database and write the report (docs/pipeline.md).")
    s.add_argument("study", metavar="{crosscode,main,paper,FILE.json}",
                   help="the study: paper (the paper's sweeps, docs/study.md), main (the main job, scripts/run-main: "
                        "the paper study's cases at the points its headline claims are judged on), crosscode (the "
                        "same cases in the core "
                        "and in YADE, compared by `compare`) or a sweep file of one's own (named points, each a set "
                        "of case keys over a base case: docs/pipeline.md, \"A sweep of one's own\"); required, "
                        "no default")
    s.add_argument("--scale", default=None, choices=["smoke", "quick", "paper"],
                   help="the cases' size: smoke (seconds, for tests), quick (minutes a case) or paper (the paper's "
                        "sizes, hours a spreading case); docs/case_files.md (default quick; for a sweep file, its "
                        "base case's own)")
    s.add_argument("--seeds", type=int, default=3, help="seeds per point (default 3)")
    s.add_argument("--workers", type=int, default=1, help="cases run at once (default 1)")
    s.add_argument("--threads", type=int, default=0, help="threads per case (default: cores / workers)")
    s.add_argument("--db", default="fineflow.db", help="results database (default fineflow.db)")
    s.add_argument("--runs", default="runs", help="run folders, case files and the study record (default runs/)")
    s.add_argument("--report", default="report", help="report directory (default report/)")
    sweeps_help = "; ".join(f"{study}: {', '.join(names)}" + (f", and when named {', '.join(STUDY_OPTIONAL_SWEEPS[study])}"
                                                               if STUDY_OPTIONAL_SWEEPS[study] else "")
                            for study, names in STUDY_SWEEPS.items())
    s.add_argument("--only", action="append", metavar="SWEEP",
                   help=f"only these sweeps ({sweeps_help}), or of a sweep file these points; repeat or "
                        "comma-separate (default: every sweep of the study but those run only when named, every "
                        "point of a sweep file)")
    s.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="set a case key in every case of the study, e.g. --set materials.steel.z0=\"1.0 nm\" "
                        "(a dotted path into the case file, docs/case_files.md; VALUE is JSON, else text); "
                        "validated by `fineflow case`; a key a sweep varies is refused. The study is then named "
                        "STUDY-SCALE-set-HASH, its labels end in -set-HASH and the report lists the keys "
                        "(repeatable; default none)")
    s.add_argument("--solver", default="core", choices=["core", "yade", "both"],
                   help="who runs the cases: core (fineflow), yade (yade_cases/run_case.py) or both (default core)")
    s.add_argument("--fineflow", default=None,
                   help="the fineflow binary (default: the source tree's build/release/fineflow, else the one "
                        "installed beside the pipeline, else fineflow on PATH)")
    s.add_argument("--yade", default="yade", help="the yade command (default yade)")
    s.add_argument("--code-version", default=None, help=argparse.SUPPRESS)  # tests: pin the expected version
    s.add_argument("--skip-failed", action="store_true",
                   help="do not retry cases that failed in an earlier invocation (default: retry them)")
    s.add_argument("--progress-seconds", type=float, default=10.0,
                   help="seconds between progress lines: cases done, running, left, ETA (default 10)")
    s.add_argument("--no-report", action="store_true",
                   help="run and ingest only; write no report (default: write it; `report` writes it later)")
    s.add_argument("--dry-run", action="store_true",
                   help="write the case files; print each run's id and estimated cost, and the total; run nothing "
                        "(default: run)")
    s.add_argument("--executor", default="local", choices=["local", "slurm"],
                   help="local: a pool of workers here; slurm: Slurm job arrays (docs/cluster.md) (default local)")
    s.add_argument("--throughput", type=float, default=None,
                   help="particle-steps/s per core the cost estimate uses (default: pipeline/cost.py's, per solver)")
    s.add_argument("--checkpoint-interval", type=float, default=600.0,
                   help="slurm: wall-clock seconds between a run's checkpoints (default 600)")
    slurm = s.add_argument_group("--executor slurm")
    slurm.add_argument("--partition", default=None, help="sbatch --partition (default: the cluster's)")
    slurm.add_argument("--account", default=None, help="sbatch --account (default: the user's)")
    slurm.add_argument("--time", default=None,
                       help="sbatch --time for every job (default: each case's estimate times 1.5, at least 10 min)")
    slurm.add_argument("--cpus-per-task", type=int, default=1, help="cores (threads) per run (default 1)")
    slurm.add_argument("--sbatch-arg", action="append", metavar="ARGS",
                       help="more sbatch arguments, e.g. --sbatch-arg='--qos=long --mem=4G' (repeatable; default none)")
    slurm.add_argument("--poll-seconds", type=float, default=30.0, help="how often squeue is asked (default 30)")
    s.set_defaults(func=cmd_study)

    st = sub.add_parser("status", help="the study's jobs: done, failed, running and left, with their cost",
                        description="List the jobs of the study records under RUNS/studies/ (every job planned into "
                                    "that runs folder): done, failed (with the first line of the error), running "
                                    "(with its progress) and left, with each one's cost.")
    st.add_argument("study", nargs="?", default=None,
                    help="the study's name, e.g. paper-smoke (default: every study record under RUNS/studies/)")
    st.add_argument("--runs", default="runs", help="the runs folder the study ran into (default runs/)")
    st.set_defaults(func=cmd_status)

    r = sub.add_parser("report", help="(re)write the report from the database",
                       description="Write index.html and report.md from the database: the bottom line, the "
                                   "comparison with the paper, the figures, failures and cost (docs/pipeline.md).")
    r.add_argument("--db", default="fineflow.db", help="results database (default fineflow.db)")
    r.add_argument("--study", default=None, help="study name, e.g. paper-quick (default: every run)")
    r.add_argument("--runs", default="runs",
                   help="runs folder whose study record lists the failures not in the database (default runs/)")
    r.add_argument("--out", default="report", help="report directory (default report/)")
    r.add_argument("--solver", default="core", choices=["core", "yade"], help="whose runs are shown (default core)")
    r.add_argument("--code-version", default=None, help="only runs of this code version (default: newest per case)")
    r.set_defaults(func=cmd_report)

    d = sub.add_parser("drift", help="metric changes between two code versions, or against a stored reference "
                                     "(--reference); exit 1 when any is flagged",
                       description="Metric changes between two code versions in one database (--base, --head), or "
                                   "of the database's runs against a stored reference (--reference); exit 1 when any "
                                   "is flagged (docs/pipeline.md, drift).")
    d.add_argument("--db", required=True, help="results database (required)")
    d.add_argument("--base", default=None,
                   help="the old code version: a code_version string, a commit prefix or a git revision (no default)")
    d.add_argument("--head", default=None, help="the new code version, as --base (no default)")
    d.add_argument("--reference", default=None, metavar="DIR",
                   help="compare the database's runs with DIR/reference.json, e.g. data/reference/smoke (no default)")
    d.add_argument("--code-version", default=None,
                   help="with --reference: only runs of this code version (default: the newest run of each point)")
    d.add_argument("--study", default=None, help="with --reference: only runs of this study, e.g. paper-smoke "
                                                 "(default: every study)")
    d.add_argument("--tolerances", default=None, help="tolerances file (default pipeline/drift_tolerances.json)")
    d.add_argument("--out", default="report/drift", help="output directory (default report/drift)")
    d.set_defaults(func=cmd_drift)

    dr = sub.add_parser("drift-reference", help="write a drift reference from a study's runs (>= 3 seeds a point)",
                        description="Write DIR/reference.json: every seed's value of every metric, per point, of the "
                                    "runs of one code version, with their provenance and why it was made; "
                                    "`drift --reference DIR` gates later runs on it (docs/pipeline.md).")
    dr.add_argument("--db", required=True, help="results database (required)")
    dr.add_argument("--code-version", required=True, help="the code version the reference is of (required)")
    dr.add_argument("--study", default=None, help="e.g. paper-smoke (default: every run of the code version)")
    dr.add_argument("--min-seeds", type=int, default=3, help="seeds a point needs to enter the reference (default 3)")
    dr.add_argument("--why", default="", help="why the reference is (re)made: kept in the file (default empty)")
    dr.add_argument("--out", required=True, help="directory for reference.json, e.g. data/reference/smoke (required)")
    dr.set_defaults(func=cmd_drift_reference)

    c = sub.add_parser("compare", help="core against YADE on every case both ran, judged on seed statistics",
                       description="Core against YADE on every case both solvers ran (the newest run of each), from "
                                   "the database and kept run folders: each metric's means, their difference with its "
                                   "95% Welch interval, and the throughputs.")
    c.add_argument("--db", default=None, help="results database with runs of both solvers (default: none, kept runs only)")
    c.add_argument("--kept", action="append", metavar="DIR",
                   help="kept run folders to add, e.g. data/reference/crosscode (repeatable; default none)")
    c.add_argument("--code-version", default=None, help="only runs of this code version (default: every one)")
    c.add_argument("--out", default="report/compare", help="where compare.md goes (default report/compare)")
    c.set_defaults(func=cmd_compare)

    optional = ", ".join(STUDY_OPTIONAL_SWEEPS["paper"])
    v = sub.add_parser("variants", help=f"the variant sweeps ({optional}) against "
                                        "the unchanged case: variants.md and the process-window figure",
                       description=f"Each variant of the sweeps {optional} against the unchanged Psi = 0 spreading "
                                   "case of the same scale: per bed quantity the variant's seed mean and its change "
                                   "with the 95% Welch interval (docs/pipeline.md).")
    v.add_argument("--db", default=None, help="results database (default: none, kept runs only)")
    v.add_argument("--kept", action="append", metavar="DIR",
                   help="kept run folders to add (default data/reference/variants; repeatable)")
    v.add_argument("--scale", default="quick", choices=["smoke", "quick", "paper"], help="the scale whose variants are set against its unchanged case (default quick)")
    v.add_argument("--out", default="report/variants", help="output folder (default report/variants)")
    v.set_defaults(func=cmd_variants)

    k = sub.add_parser("keep", help="copy a study's finished runs (run.json, case.json, metrics.json) into a "
                                    "kept set under data/reference/",
                       description="Copy the run.json, case.json and metrics.json of a study's finished runs (from "
                                   "its study record) into a kept set, one folder per run named by its label; a run "
                                   "that is not completed is skipped with its reason.")
    k.add_argument("study", help="the study record's name, e.g. paper-quick (runs/studies/NAME.json); required")
    k.add_argument("--runs", default="runs", help="the study's run folders (default runs/)")
    k.add_argument("--only", action="append", metavar="SWEEP", help="only these sweeps (repeat or comma-separate; default: every sweep)")
    k.add_argument("--into", required=True, help="the kept set, e.g. data/reference/variants (required)")
    k.set_defaults(func=cmd_keep)
    for command in sub.choices.values():
        for action in command._actions:
            # what an option's value is, as docs/pipeline.md writes it, not argparse's upper-cased name
            if action.option_strings and action.metavar is None and action.choices is None and action.nargs != 0:
                action.metavar = METAVARS.get(action.dest, action.metavar)
    return p


MODULES = ("numpy", "scipy", "matplotlib")


def interpreter_refusal() -> str | None:
    """Why this interpreter cannot run the pipeline (it lacks numpy, scipy or matplotlib) and
    which one can, in one line; None when it can."""
    import importlib.util
    missing = [m for m in MODULES if importlib.util.find_spec(m) is None]
    if not missing:
        return None
    import shutil
    import subprocess
    # each asked, not judged by its path: a venv's python3 is Debian's binary without its packages
    for candidate in dict.fromkeys(c for c in ("/usr/bin/python3", shutil.which("python3")) if c):
        try:
            ok = subprocess.run([candidate, "-c", "import " + ", ".join(MODULES)], capture_output=True,
                                timeout=60).returncode == 0
        except (OSError, subprocess.TimeoutExpired):
            ok = False
        if ok:
            return (f"pipeline: error: {sys.executable} has no {', '.join(missing)}: run the pipeline with "
                    f"{candidate} -m pipeline (or scripts/fineflow-study), which has them")
    return (f"pipeline: error: {sys.executable} has no {', '.join(missing)}, nor has any other python3 here: "
            "install Debian's python3-numpy, python3-scipy and python3-matplotlib (scripts/install-deps) and run "
            "/usr/bin/python3 -m pipeline")


def main(argv=None) -> int:
    p = build_parser()
    args = p.parse_args(argv)
    refusal = interpreter_refusal()
    if refusal:
        print(refusal, file=sys.stderr)
        return 2
    if getattr(args, "workers", 1) < 1:
        p.error("--workers: must be >= 1")
    if args.command == "study":
        if args.cpus_per_task < 1:
            p.error(f"--cpus-per-task: is {args.cpus_per_task}, allowed >= 1")
        if not args.poll_seconds > 0:
            p.error(f"--poll-seconds: is {args.poll_seconds}, allowed > 0")
        if args.throughput is not None and not args.throughput > 0:
            p.error(f"--throughput: is {args.throughput}, allowed > 0 (particle-steps/s per core)")
        if not args.checkpoint_interval >= 0:
            p.error(f"--checkpoint-interval: is {args.checkpoint_interval}, allowed >= 0 (0: none by time)")
        given = [o for o, v in (("--partition", args.partition), ("--account", args.account), ("--time", args.time),
                                ("--sbatch-arg", args.sbatch_arg), ("--cpus-per-task", args.cpus_per_task != 1))
                 if v]
        if args.executor != "slurm" and given:
            p.error(f"{', '.join(given)}: only with --executor slurm")
    return args.func(args)


def cli() -> int:
    """main() as the command line runs it: a reader that goes away before the output ends
    (`python3 -m pipeline status | head`) ends the command quietly, exit 141 (128 + SIGPIPE, what
    a shell tool killed by SIGPIPE gives; Python ignores SIGPIPE, so the write raises instead)."""
    try:
        try:
            code = main()
        except SystemExit as e:  # argparse's --help and refusals: their output is flushed below too
            code = e.code
        sys.stdout.flush()  # output still buffered fails here, inside the try, not at exit
        return code
    except BrokenPipeError:
        # Python flushes stdout again as it exits: onto /dev/null, so that fails no more
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141


if __name__ == "__main__":
    sys.exit(cli())
