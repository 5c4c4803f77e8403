"""A drift reference: a study's metrics with several seeds per point from one stated code version,
kept in the repository (data/reference/smoke/), and the gate that compares a later study's runs
with it against the reference's own seed spread (docs/pipeline.md, "drift against a
reference"). This is the one reader and the one writer of reference.json."""
from __future__ import annotations

import math
import platform
import time
from dataclasses import dataclass
from pathlib import Path

from scipy import stats as st

from fineflow_formats.run_folder import write_json

from . import db as results
from .points import point_label
from .runner import read_option_json
from .sweeps import SINGLE_SEED_SWEEPS

FORMAT = "fineflow-drift-reference"
VERSION = 1
FILE = "reference.json"


class ReferenceError(ValueError):
    pass


def _key(name: str, stage: str) -> str:
    return f"{name}@{stage}"


def build_reference(db_path: Path, study: str | None, code_version: str, solver: str = "core",
                    min_seeds: int = 3, why: str = "") -> dict:
    """The reference document from the database: every completed run of `solver` under
    `code_version` (of `study` if given), grouped into points by case name and scale, each
    metric's value per seed. Refused when a point has fewer than `min_seeds` seeds, except in
    the sweeps without random input (the escape test: one seed)."""
    runs = [r for r in results.load_runs(db_path, study=study, solver=solver, status="completed")
            if results.same_code_version(code_version, r.code_version)]
    if not runs:
        raise ReferenceError(f"no completed {solver} run of code version {code_version!r} in {db_path}"
                             + (f" (study {study})" if study else ""))
    newest: dict[str, results.Run] = {}
    for r in runs:  # oldest first: the newest run of a case wins
        newest[r.case_id] = r
    points: dict[str, dict] = {}
    for r in sorted(newest.values(), key=lambda r: (point_label(r), r.seed or 0)):
        p = points.setdefault(point_label(r), {"point": point_label(r), "sweep": r.sweep, "seeds": [], "case_ids": [],
                                              "metrics": {}})
        if r.seed in p["seeds"]:
            raise ReferenceError(f"{p['point']}: two cases with seed {r.seed} ({r.case_id} and another): "
                                 "a point's cases must differ only by their seed")
        p["seeds"].append(r.seed)
        p["case_ids"].append(r.case_id)
    for r in sorted(newest.values(), key=lambda r: (point_label(r), r.seed or 0)):
        p = points[point_label(r)]
        i = p["seeds"].index(r.seed)
        for (name, stage), (value, unit, _note) in r.metrics.items():
            m = p["metrics"].setdefault(_key(name, stage), {"unit": unit, "values": [None] * len(p["seeds"])})
            m["values"][i] = value
    thin = [f"{p['point']} ({len(p['seeds'])})" for p in points.values()
            if len(p["seeds"]) < min_seeds and p["sweep"] not in SINGLE_SEED_SWEEPS]
    if thin:
        raise ReferenceError(f"points with fewer than {min_seeds} seeds: {', '.join(thin)}")
    commits = sorted({r.commit for r in newest.values()})
    return {"format": FORMAT, "version": VERSION, "code_version": code_version, "commit": commits[0] if len(commits) == 1 else commits,
            "dirty": any(r.dirty for r in newest.values()), "solver": solver, "study": study,
            "scales": sorted({r.scale for r in newest.values() if r.scale}),
            "hosts": sorted({r.host for r in newest.values()}), "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
            "created_by": f"python3 -m pipeline drift-reference on {platform.node()}", "why": why,
            "points": sorted(points.values(), key=lambda p: p["point"])}


def write_reference(doc: dict, out_dir: Path) -> Path:
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / FILE
    write_json(path, doc)
    return path


def read_reference(ref_dir: Path) -> dict:
    path = Path(ref_dir) / FILE
    doc = read_option_json(path, "--reference", ReferenceError)
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise ReferenceError(f"--reference: {path}: format is {doc.get('format') if isinstance(doc, dict) else doc!r}, "
                             f"allowed {FORMAT!r}")
    if doc.get("version") != VERSION:
        raise ReferenceError(f"--reference: {path}: version is {doc.get('version')!r}, allowed {VERSION}")
    for key in ("code_version", "points"):
        if key not in doc:
            raise ReferenceError(f"--reference: {path}: missing key {key!r}")
    for i, p in enumerate(doc["points"]):
        where = f"--reference: {path}: points[{i}]"
        if not isinstance(p, dict) or not isinstance(p.get("point"), str) or not isinstance(p.get("metrics"), dict):
            raise ReferenceError(f"{where}: needs a string 'point' and an object 'metrics'")
        n = len(p.get("seeds", []))
        for k, m in p["metrics"].items():
            values = m.get("values") if isinstance(m, dict) else None
            if not isinstance(values, list) or len(values) != n or not all(v is None or isinstance(v, (int, float))
                                                                           for v in values):
                raise ReferenceError(f"{where}.metrics[{k!r}].values: must be {n} numbers or nulls (one per seed)")
    return doc


# --------------------------------------------------------------------------------------------
# The gate
@dataclass
class GateRow:
    sweep: str
    metric: str          # name@stage
    points: int          # points compared
    pooled_sd: float | None
    dof: int
    mean_z: float | None  # mean standardised deviation over the points
    max_z: float | None   # largest |standardised deviation| of one point
    mean_bound: float | None
    max_bound: float | None
    flagged: bool
    reason: str
    worst_point: str = ""


def _finite(values) -> list[float]:
    return [float(v) for v in values if v is not None and math.isfinite(float(v))]


def outcome_tail(hits_ref: int, n_ref: int, hits_ours: int, n_ours: int, at_least: bool = True) -> float:
    """For n_ref + n_ours exchangeable runs of which hits_ref + hits_ours show an outcome (a value
    off the one every reference run has, or a metric being defined), the probability that the
    n_ours new runs hold at least (at_least) or at most hits_ours of them: hypergeometric."""
    total, hits = n_ref + n_ours, hits_ref + hits_ours
    if at_least:
        return float(st.hypergeom.sf(hits_ours - 1, total, hits, n_ours))
    return float(st.hypergeom.cdf(hits_ours, total, hits, n_ours))


def gate(doc: dict, db_path: Path, config: dict, code_version: str | None = None, solver: str = "core",
         study: str | None = None) -> tuple[list[GateRow], list[str]]:
    """Compare the database's runs (the newest completed run of each point and seed, of
    `code_version` if given) with the reference, per sweep and metric@stage:

    - z_i = (x_i - mean_i) / (s sqrt(1 + 1/n_i)) for each point i and each run of it, with mean_i
      the reference's mean of the point's n_i seeds and s the reference's seed-to-seed standard
      deviation pooled over the sweep's points (dof = sum (n_i - 1)): a new realisation of the
      same physics gives z ~ t(dof);
    - flagged when the mean of z over the sweep (a systematic shift) or the largest |z| (one
      point gone astray) passes its t bound at the family confidence, Bonferroni-corrected over
      every test made (so chaotic divergence within the seed spread fails 1 - confidence of the
      time at most);
    - a metric with zero seed spread must equal the reference within zero_spread_abs +
      zero_spread_rel x |mean| at a point without random input (one seed, SINGLE_SEED_SWEEPS);
      elsewhere a value can be one the seed rarely changes (a fraction that is nearly always 0),
      so the number of runs off the reference's value is tested against the reference's own
      runs, as exchangeable draws (outcome_tail below alpha: flagged; a changed set-up moves
      every run);
    - a metric the reference has at some point but the runs never define is flagged (missing)
      when that is unlikely for exchangeable runs (outcome_tail), or at once without random input.

    Returns the rows and warnings (points of the reference not run, per-point definedness)."""
    cfg = config.get("reference", {})
    confidence = cfg.get("family_confidence", 0.99)
    zero_abs, zero_rel = cfg.get("zero_spread_abs", 1e-12), cfg.get("zero_spread_rel", 1e-9)
    runs = [r for r in results.load_runs(db_path, study=study, solver=solver, status="completed")
            if code_version is None or results.same_code_version(code_version, r.code_version)]
    newest: dict[tuple[str, int | None], results.Run] = {}
    for r in runs:
        newest[(point_label(r), r.seed)] = r
    by_point: dict[str, list] = {}
    for (label, _), r in newest.items():
        by_point.setdefault(label, []).append(r)
    warnings = []
    ref_points = {p["point"]: p for p in doc["points"]}
    missing_points = sorted(set(ref_points) - set(by_point))
    if missing_points:
        warnings.append(f"{len(missing_points)} reference points have no run: {', '.join(missing_points)}")
    unknown = sorted(set(by_point) - set(ref_points))
    if unknown:
        warnings.append(f"{len(unknown)} points are not in the reference: {', '.join(unknown)}")

    # the tests: (sweep, metric) -> [(point, reference values, run values)]
    tests: dict[tuple[str, str], list] = {}
    for label, p in ref_points.items():
        if label not in by_point:
            continue
        for key, m in p["metrics"].items():
            name, stage = key.split("@", 1)
            ours = [r.value(name, stage) for r in by_point[label]]
            tests.setdefault((p.get("sweep") or "", key), []).append((label, m["values"], ours))
    n_tests = max(1, len(tests))
    alpha = (1.0 - confidence) / n_tests  # Bonferroni over the tests; each test has two statistics
    rows = []
    for (sweep, key), entries in sorted(tests.items()):
        ref_defined = [(label, _finite(ref), _finite(ours), ref, ours) for label, ref, ours in entries]
        random_input = sweep not in SINGLE_SEED_SWEEPS
        if any(ref for _, ref, _, _, _ in ref_defined) and not any(ours for _, _, ours, _, _ in ref_defined):
            defined_ref = sum(len(ref) for _, ref, _, _, _ in ref_defined)
            n_ref = sum(len(raw) for _, _, _, raw, _ in ref_defined)
            n_ours = sum(len(raw) for _, _, _, _, raw in ref_defined)
            p_missing = outcome_tail(defined_ref, n_ref, 0, n_ours, at_least=False) if random_input else 0.0
            if p_missing < alpha:
                rows.append(GateRow(sweep, key, 0, None, 0, None, None, None, None, True,
                                    "missing: the reference defines it, these runs never do"))
            else:
                warnings.append(f"{sweep} {key}: the reference defines it in {defined_ref} of {n_ref} runs, these "
                                f"{n_ours} runs never do (p = {p_missing:.2g} for exchangeable runs: not flagged)")
            continue
        for label, ref, ours, raw_ref, raw_ours in ref_defined:
            if (not ours) != (not ref) and any(v is not None for v in raw_ours + raw_ref):
                warnings.append(f"{label} {key}: defined in {'the runs' if ours else 'the reference'} only")
        usable = [(label, ref, ours) for label, ref, ours, _, _ in ref_defined if ref and ours]
        if not usable:
            continue
        dof = sum(len(ref) - 1 for _, ref, _ in usable)
        ss = sum(sum((x - sum(ref) / len(ref)) ** 2 for x in ref) for _, ref, _ in usable)
        sd = math.sqrt(ss / dof) if dof > 0 else None
        scale = max(abs(sum(ref) / len(ref)) for _, ref, _ in usable)
        if sd is None or sd <= zero_abs + zero_rel * scale:
            # no seed spread: the value must not move
            worst, worst_point, off = 0.0, "", 0
            for label, ref, ours in usable:
                mean = sum(ref) / len(ref)
                for x in ours:
                    excess = abs(x - mean) - (zero_abs + zero_rel * abs(mean))
                    off += excess > 0.0
                    if excess > worst:
                        worst, worst_point = excess, label
            n_ref, n_ours = sum(len(ref) for _, ref, _ in usable), sum(len(ours) for _, _, ours in usable)
            p_off = outcome_tail(0, n_ref, off, n_ours) if random_input and off else 0.0
            flagged = worst > 0.0 and p_off < alpha
            if not flagged and worst > 0.0:
                reason = (f"no seed spread in the reference's {n_ref} runs; {off} of {n_ours} runs off it "
                          f"(p = {p_off:.2g} for exchangeable runs: within chance)")
            else:
                reason = "changed; the reference has no seed spread" if flagged else "no seed spread: unchanged"
            rows.append(GateRow(sweep, key, len(usable), sd, dof, None, None, None, None, flagged, reason, worst_point))
            continue
        z = []
        for label, ref, ours in usable:
            mean = sum(ref) / len(ref)
            for x in ours:
                z.append(((x - mean) / (sd * math.sqrt(1.0 + 1.0 / len(ref))), label))
        mean_z = sum(v for v, _ in z) / len(z)
        worst_z, worst_point = max(z, key=lambda t: abs(t[0]))
        # bounds: the k deviations share one estimate s, so sqrt(k) x mean z is exactly
        # t(dof)-distributed; each z is t(dof) too, and the largest of k is Bonferroni-bounded
        k = len(z)
        mean_bound = float(st.t.ppf(1.0 - alpha / 4.0, dof)) / math.sqrt(k) if k > 1 else None
        max_bound = float(st.t.ppf(1.0 - alpha / (4.0 * k), dof))
        beyond_mean = mean_bound is not None and abs(mean_z) > mean_bound
        beyond_max = abs(worst_z) > max_bound
        reason = ("systematic shift beyond the seed spread" if beyond_mean else "") + \
                 ("; " if beyond_mean and beyond_max else "") + \
                 (f"one point beyond the seed spread ({worst_point})" if beyond_max else "")
        rows.append(GateRow(sweep, key, len(usable), sd, dof, mean_z, abs(worst_z), mean_bound, max_bound,
                            beyond_mean or beyond_max, reason or "within the seed spread", worst_point))
    return rows, warnings


def write_gate(rows: list[GateRow], warnings: list[str], doc: dict, db_path: Path, out_dir: Path) -> Path:
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    g = lambda v: "" if v is None else f"{v:.4g}"  # noqa: E731
    md = [f"# Drift against the reference of `{doc['code_version']}`", "",
          f"Database `{db_path}`; reference created {doc.get('created', '?')} ({doc.get('why', '')}). "
          f"{sum(r.flagged for r in rows)} of {len(rows)} metric tests flagged.", "",
          "| sweep | metric | points | pooled seed sd | dof | mean z | bound | max abs z | bound | flagged |",
          "|---|---|---|---|---|---|---|---|---|---|"]
    for r in sorted(rows, key=lambda r: (not r.flagged, r.sweep, r.metric)):
        md.append(f"| {r.sweep} | {r.metric} | {r.points} | {g(r.pooled_sd)} | {r.dof} | {g(r.mean_z)} | {g(r.mean_bound)} | "
                  f"{g(r.max_z)} | {g(r.max_bound)} | {'**yes**: ' + r.reason if r.flagged else r.reason} |")
    if warnings:
        md += ["", "## Warnings", ""] + [f"- {w}" for w in warnings]
    path = out_dir / "drift_reference.md"
    path.write_text("\n".join(md) + "\n")
    return path
