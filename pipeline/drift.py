"""Drift between two code versions: every metric of every case run under both, its change,
flagged beyond the per-metric tolerance (drift_tolerances.json) and the seed-to-seed noise."""
from __future__ import annotations

import csv
import math
import subprocess
from dataclasses import dataclass
from pathlib import Path

from scipy import stats as st

from . import db as results
from .points import point_key, point_label
from .runner import read_option_json

DEFAULT_TOLERANCES = Path(__file__).with_name("drift_tolerances.json")


class DriftError(ValueError):
    pass


def load_tolerances(path: Path | None) -> dict:
    path = Path(path or DEFAULT_TOLERANCES)
    config = read_option_json(path, "--tolerances", DriftError)
    for key in ("default", "noise_confidence"):
        if key not in config:
            raise DriftError(f"--tolerances: {path}: missing key {key!r}")
    for name, tol in [("default", config["default"])] + [(f"metrics.{k}", v) for k, v in config.get("metrics", {}).items()]:
        for part in ("abs", "rel"):
            value = tol.get(part) if isinstance(tol, dict) else None
            if not isinstance(value, (int, float)) or value < 0:
                raise DriftError(f"--tolerances: {path}: {name}.{part}: is {value!r}, allowed a number >= 0")
    c = config["noise_confidence"]
    if not isinstance(c, (int, float)) or not 0.5 <= c < 1:
        raise DriftError(f"--tolerances: {path}: noise_confidence: is {c!r}, allowed [0.5, 1)")
    ref = config.get("reference", {})
    if not isinstance(ref, dict):
        raise DriftError(f"--tolerances: {path}: reference: must be an object")
    for key, value in ref.items():
        if key.startswith("_"):
            continue
        if key == "family_confidence":
            if not isinstance(value, (int, float)) or not 0.5 <= value < 1:
                raise DriftError(f"--tolerances: {path}: reference.family_confidence: is {value!r}, allowed [0.5, 1)")
        elif key in ("zero_spread_abs", "zero_spread_rel"):
            if not isinstance(value, (int, float)) or value < 0:
                raise DriftError(f"--tolerances: {path}: reference.{key}: is {value!r}, allowed a number >= 0")
        else:
            raise DriftError(f"--tolerances: {path}: reference.{key}: unknown key, allowed family_confidence, "
                             "zero_spread_abs, zero_spread_rel")
    return config


def tolerance(config: dict, name: str, base: float) -> float:
    t = config.get("metrics", {}).get(name, config["default"])
    return t["abs"] + t["rel"] * abs(base)


def resolve_version(db_path: Path, rev: str, repo: Path | None = None) -> str:
    """A code version in the database from REV: a code_version string, a commit prefix, or any
    git revision of the repository (resolved to its commit)."""
    rows = results.fr.code_versions(db_path)
    exact = [r["code_version"] for r in rows if r["code_version"] == rev]
    if exact:
        return exact[0]
    commits = {rev.lower()}
    try:
        out = subprocess.run(["git", "-C", str(repo or Path.cwd()), "rev-parse", "--verify", "--quiet", rev + "^{commit}"],
                             capture_output=True, text=True)
        if out.returncode == 0:
            commits.add(out.stdout.strip())
    except OSError:
        pass
    matches = sorted({r["code_version"] for r in rows for c in commits if c and r["commit_sha"].startswith(c)})
    if len(matches) == 1:
        return matches[0]
    known = ", ".join(sorted({r["code_version"] for r in rows})) or "none"
    if not matches:
        raise DriftError(f"{rev!r}: no code version in {db_path} matches (known: {known})")
    raise DriftError(f"{rev!r} matches several code versions ({', '.join(matches)}): give one of them exactly")


@dataclass
class Row:
    point: str
    case_id: str
    seed: int | None
    solver: str
    metric: str
    stage: str
    unit: str
    base: float | None
    head: float | None
    change: float | None
    tolerance: float | None
    noise: float | None         # bound on the point's mean change from the seed-to-seed noise
    point_change: float | None  # the point's mean change over its seeds
    flagged: bool
    reason: str


def drift_rows(db_path: Path, base: str, head: str, config: dict) -> list[Row]:
    runs = [r for r in results.load_runs(db_path, status="completed") if r.code_version in (base, head)]
    by_version = {base: {}, head: {}}
    for r in runs:
        by_version[r.code_version][(r.case_id, r.solver)] = r  # newest wins (oldest first)
    common = sorted(set(by_version[base]) & set(by_version[head]))
    # points: cases that differ only by seed
    groups: dict[tuple, list[tuple]] = {}
    for key in common:
        b = by_version[base][key]
        groups.setdefault((point_key(b), b.solver), []).append(key)
    rows: list[Row] = []
    for (_, solver), keys in sorted(groups.items(), key=lambda g: point_label(by_version[base][g[1][0]])):
        metrics = sorted(set().union(*[set(by_version[base][k].metrics) | set(by_version[head][k].metrics) for k in keys]))
        label = point_label(by_version[base][keys[0]])
        for name, stage in metrics:
            pairs = []
            for k in keys:
                b, h = by_version[base][k].metrics.get((name, stage)), by_version[head][k].metrics.get((name, stage))
                pairs.append((k, b, h))
            noise, point_change = _noise(pairs, config["noise_confidence"])
            for k, b, h in pairs:
                bv, hv = (b[0] if b else None), (h[0] if h else None)
                unit = (b or h)[1]
                seed = by_version[base][k].seed
                if b is None or h is None:
                    rows.append(Row(label, k[0], seed, solver, name, stage, unit, bv, hv, None, None, noise, point_change,
                                    True, "missing in " + ("base" if b is None else "head")))
                    continue
                if bv is None or hv is None:
                    same = bv is None and hv is None
                    rows.append(Row(label, k[0], seed, solver, name, stage, unit, bv, hv, None, None, noise, point_change,
                                    not same, "" if same else "defined in one version only"))
                    continue
                change = hv - bv
                tol = tolerance(config, name, bv)
                beyond_tol = abs(change) > tol
                beyond_noise = noise is None or abs(point_change) > noise
                flagged = beyond_tol and beyond_noise
                reason = ("beyond tolerance" + (" (noise unknown: fewer than 2 seeds)" if noise is None else " and seed noise")
                          if flagged else ("within seed noise" if beyond_tol else ""))
                rows.append(Row(label, k[0], seed, solver, name, stage, unit, bv, hv, change, tol, noise, point_change,
                                flagged, reason))
    return rows


def _noise(pairs, confidence: float) -> tuple[float | None, float | None]:
    """The point's mean change over its seeds and the bound a change of realisation alone would
    stay under: t(confidence, 2n-2) x sqrt(2/n) x the pooled seed-to-seed standard deviation.
    A code change that only reshuffles the chaotic realisations moves every seed by about
    sqrt(2) sigma at random, and the mean by sqrt(2/n) sigma."""
    both = [(b[0], h[0]) for _, b, h in pairs if b and h and b[0] is not None and h[0] is not None]
    if not both:
        return None, None
    n = len(both)
    point_change = sum(h - b for b, h in both) / n
    if n < 2:
        return None, point_change
    bs, hs = [b for b, _ in both], [h for _, h in both]
    var = lambda xs: sum((x - sum(xs) / len(xs)) ** 2 for x in xs) / (len(xs) - 1)  # noqa: E731
    sigma = math.sqrt((var(bs) + var(hs)) / 2.0)
    dof = 2 * n - 2
    return float(st.t.ppf(0.5 + confidence / 2.0, dof)) * math.sqrt(2.0 / n) * sigma, point_change


def _g(v) -> str:
    return "" if v is None else f"{v:.6g}"


def write_outputs(rows: list[Row], db_path: Path, base: str, head: str, out_dir: Path) -> list[Path]:
    out_dir.mkdir(parents=True, exist_ok=True)
    csv_path = out_dir / "drift.csv"
    with open(csv_path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["point", "case_id", "seed", "solver", "metric", "stage", "unit", "base", "head", "change",
                    "tolerance", "noise_bound", "point_mean_change", "flagged", "reason"])
        for r in rows:
            w.writerow([r.point, r.case_id, r.seed, r.solver, r.metric, r.stage, r.unit, _g(r.base), _g(r.head),
                        _g(r.change), _g(r.tolerance), _g(r.noise), _g(r.point_change), int(r.flagged), r.reason])
    md = [f"# Drift: `{base}` -> `{head}`", "", f"Database `{db_path}`; {len({r.case_id for r in rows})} cases run "
          f"under both; {sum(r.flagged for r in rows)} of {len(rows)} metric values flagged.", "",
          "| point | seed | metric | stage | base | head | change | tolerance | noise bound | flagged |",
          "|---|---|---|---|---|---|---|---|---|---|"]
    for r in sorted(rows, key=lambda r: (not r.flagged, r.point, r.metric, r.stage, r.seed or 0)):
        md.append(f"| {r.point} | {r.seed} | {r.metric} | {r.stage} | {_g(r.base)} | {_g(r.head)} | {_g(r.change)} | "
                  f"{_g(r.tolerance)} | {_g(r.noise)} | {'**yes**: ' + r.reason if r.flagged else r.reason or 'no'} |")
    md_path = out_dir / "drift.md"
    md_path.write_text("\n".join(md) + "\n")
    return [csv_path, md_path] + plot_versions(rows, db_path, out_dir)


def plot_versions(rows: list[Row], db_path: Path, out_dir: Path) -> list[Path]:
    """Each metric's value against the code version, relative to the first version that has it,
    one line per case (flagged metrics first, at most 12 panels)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    order = results.code_version_order(db_path)
    runs = [r for r in results.load_runs(db_path, status="completed")]
    metrics = []
    for r in sorted(rows, key=lambda r: not r.flagged):
        if (r.metric, r.stage) not in metrics:
            metrics.append((r.metric, r.stage))
    metrics = metrics[:12]
    case_ids = {r.case_id for r in rows}
    cols = min(3, max(1, len(metrics)))
    nrows = max(1, math.ceil(len(metrics) / cols))
    fig, axes = plt.subplots(nrows, cols, figsize=(5 * cols, 3.2 * nrows), squeeze=False)
    flagged = {(r.metric, r.stage) for r in rows if r.flagged}
    for ax, (name, stage) in zip(axes.flat, metrics):
        for case_id in sorted(case_ids):
            points = {}
            for r in runs:
                v = r.value(name, stage) if r.case_id == case_id else None
                if v is not None:
                    points[order.index(r.code_version)] = v
            if not points:
                continue
            xs = sorted(points)
            ref = points[xs[0]]
            ys = [points[x] / ref - 1.0 if ref else points[x] - ref for x in xs]
            ax.plot(xs, ys, marker="o", alpha=0.6)
        ax.set_title(f"{name} @ {stage}" + (" (flagged)" if (name, stage) in flagged else ""), fontsize=9,
                     color="tab:red" if (name, stage) in flagged else "black")
        ax.set_xticks(range(len(order)))
        ax.set_xticklabels(order, rotation=30, ha="right", fontsize=7)
        ax.set_ylabel("relative to the first version", fontsize=8)
    for ax in list(axes.flat)[len(metrics):]:
        ax.axis("off")
    fig.tight_layout()
    paths = [out_dir / "drift_versions.png", out_dir / "drift_versions.svg"]
    for p in paths:
        fig.savefig(p, dpi=110)
    plt.close(fig)
    return paths
