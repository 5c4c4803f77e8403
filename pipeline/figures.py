"""The paper's figures from the database (and final snapshots for the views), each beside the
paper's values or ranges (paper_values.py), seed means with 95% CIs. PNG and SVG."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import EllipseCollection  # noqa: E402

from . import db as results  # noqa: E402
from . import paper_values as paper  # noqa: E402
from . import quantities as q  # noqa: E402
from .analysis import Point, repose_powder, sweep_points, sweep_x  # noqa: E402
from .snapshots import SnapshotError, read_snapshot, snapshot_path  # noqa: E402
from .stats import estimate  # noqa: E402
from .sweeps import REPOSE_POWDERS, repose_sweep  # noqa: E402

PAPER_STYLE = dict(color="tab:red", alpha=0.15, label="paper (axis range)")
PAPER_POINT = dict(color="tab:red", marker="*", markersize=12, linestyle="none", label="paper")
SPECIES_COLOURS = ["tab:blue", "tab:orange", "tab:green", "tab:purple"]


def _save(fig, out_dir: Path, name: str) -> list[Path]:
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = [out_dir / f"{name}.png", out_dir / f"{name}.svg"]
    for p in paths:
        fig.savefig(p, dpi=120, bbox_inches="tight")
    plt.close(fig)
    return paths


def _legend(ax):
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7)


def _no_data(ax, what: str):
    ax.text(0.5, 0.5, f"no data\n({what})", ha="center", va="center", transform=ax.transAxes, color="grey")


def _errorbars(ax, points: list[Point], label: str, scale: float = 1.0, **kw) -> bool:
    pts = [p for p in points if p.estimate is not None]
    if not pts:
        return False
    x = np.array([p.x for p in pts], dtype=float)
    y = np.array([p.estimate.mean for p in pts]) * scale
    err = np.array([p.estimate.half_width or 0.0 for p in pts]) * scale
    n = max(p.estimate.n for p in pts)
    ax.errorbar(x, y, yerr=err, marker="o", capsize=3, label=f"{label} (mean, 95% CI, n<={n})", **kw)
    for p in pts:  # the seeds themselves, faint
        ax.plot([p.x] * len(p.values), np.array(p.values) * scale, ".", color="grey", alpha=0.4, markersize=3)
    return True


def _band(ax, lo: float, hi: float, scale: float = 1.0, x_range=None):
    if x_range is None:
        ax.axhspan(lo * scale, hi * scale, **PAPER_STYLE)
    else:
        ax.fill_between(x_range, lo * scale, hi * scale, **PAPER_STYLE)


def _view(ax, run_dir: str, plane: str, title: str) -> bool:
    """Particles of the final snapshot as discs in the x-z (side) or x-y (top) plane."""
    try:
        s = read_snapshot(snapshot_path(run_dir, "final"))
    except (OSError, SnapshotError) as e:
        _no_data(ax, f"final snapshot: {type(e).__name__}")
        ax.set_title(title, fontsize=9)
        return False
    d = s.data
    horizontal = d["x"] * 1e6
    vertical = (d["z"] if plane == "side" else d["y"]) * 1e6
    order = np.argsort(d["y"] if plane == "side" else d["z"])  # nearer/higher particles drawn last
    colours = [SPECIES_COLOURS[int(k) % len(SPECIES_COLOURS)] for k in d["species"][order]]
    width = 2e6 * d["radius"][order]
    ax.add_collection(EllipseCollection(width, width, np.zeros_like(width), units="xy",
                                        offsets=np.column_stack([horizontal[order], vertical[order]]),
                                        offset_transform=ax.transData, facecolors=colours, edgecolors="none"))
    if len(d["x"]):
        pad = 2e6 * d["radius"].max()
        ax.set_xlim(horizontal.min() - pad, horizontal.max() + pad)
        ax.set_ylim((0 if plane == "side" else vertical.min()) - pad, vertical.max() + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x (um)")
    ax.set_ylabel("z (um)" if plane == "side" else "y (um)")
    ax.set_title(title, fontsize=9)
    return True


def _first_seed(points: list[Point], x) -> object | None:
    for p in points:
        if p.x == x and p.runs:
            return sorted(p.runs, key=lambda r: r.seed or 0)[0]
    return None


# --------------------------------------------------------------------------------------------
def fig05(runs, out: Path) -> list[Path]:
    # one row per powder that has repose runs (the baseline first), z0 = 0.5 and 1.0 nm side by side
    repose = [r for r in runs if r.sweep in ("repose", "repose_fines")]
    powders = [p for p in REPOSE_POWDERS if any(repose_powder(r) == p for r in repose)] or ["baseline"]
    fig, axes = plt.subplots(len(powders), 2, figsize=(11, 4 * len(powders)), squeeze=False)
    for row, powder in zip(axes, powders):
        mine = [r for r in repose if repose_powder(r) == powder]
        pts = sweep_points(mine, repose_sweep(powder), q.REPOSE_ANGLE)
        kept = sweep_points(mine, repose_sweep(powder), q.REPOSE_RETAINED)
        for ax, z0 in zip(row, (0.5, 1.0)):
            run = _first_seed(pts, z0)
            angle = next((p.estimate for p in pts if p.x == z0 and p.estimate), None)
            retained = next((p.estimate for p in kept if p.x == z0 and p.estimate), None)
            title = f"{powder}, z0 = {z0:g} nm" + (f": angle {angle.text('{:.3g}')} deg" if angle else "")
            title += f", retained {retained.text('{:.2f}')}" if retained else ""
            if run is None:
                _no_data(ax, f"{powder} repose run at z0 = {z0:g} nm")
                ax.set_title(title, fontsize=9)
            else:
                _view(ax, run.run_dir, "side", title + f"\n(seed {run.seed}, final)")
    fig.suptitle(f"Figure 5: repose heaps. Paper: {paper.REPOSE_STATEMENT}", fontsize=10)
    return _save(fig, out, "fig05_repose")


def fig08(runs, db_path: Path, out: Path) -> list[Path]:
    fig, ax = plt.subplots(figsize=(6.5, 4))
    drawn = False
    histograms = results.load_series(db_path, *q.ADHERED_HISTOGRAM)
    for powder in ("pda", "pdb", "pdc"):
        series = [histograms[r.run_id] for r in runs
                  if r.sweep == "tapoff" and r.status == "completed" and sweep_x(r) == powder and r.run_id in histograms]
        if not series:
            continue
        x = np.array(series[0][0]) * 1e6
        rows = [np.array([v if v is not None else np.nan for v in s[1]]) for s in series if len(s[0]) == len(x)]
        est = [estimate(col) for col in np.array(rows).T]
        mean = np.array([e.mean if e else np.nan for e in est])
        hw = np.array([e.half_width or 0.0 if e else 0.0 for e in est])
        ax.plot(x, mean, marker="o", label=f"{powder} (mean of {len(rows)} seeds)")
        ax.fill_between(x, mean - hw, mean + hw, alpha=0.2)
        drawn = True
    ax.axvline(paper.ADHERED_MAX_DIAMETER * 1e6, color="tab:red", label="paper: no adhering d > 27 um")
    ax.axvline(paper.ADHERED_BREAK_DIAMETER * 1e6, color="tab:red", linestyle="--", label="paper: break near 20 um")
    if not drawn:
        _no_data(ax, f"series {q.ADHERED_HISTOGRAM[0]}")
    ax.set_xlabel("diameter (um)")
    ax.set_ylabel("adhering particles")
    ax.set_title("Figure 8: size distribution of the adhering particles (tap-off, z0 = 0.7 nm)", fontsize=10)
    _legend(ax)
    return _save(fig, out, "fig08_adhered_sizes")


def fig12(runs, out: Path) -> list[Path]:
    pts = sweep_points(runs, "spreading", q.PSI)
    fig, axes = plt.subplots(3, 2, figsize=(13, 9))
    for row, psi in zip(axes, (0.0, 2.0, 4.0)):
        run = _first_seed(pts, psi)
        for ax, plane in zip(row, ("side", "top")):
            title = f"Psi = {psi:g}%, {plane} view"
            if run is None:
                _no_data(ax, f"spreading run at Psi = {psi:g}%")
                ax.set_title(title, fontsize=9)
            else:
                _view(ax, run.run_dir, plane, title + f" (seed {run.seed}, final)")
    fig.suptitle("Figure 12: the spread bed (blue: coarse, orange: fine). Paper: Psi = 4% clumps and moves with the blade",
                 fontsize=10)
    fig.tight_layout()
    return _save(fig, out, "fig12_bed_views")


def fig13(runs, out: Path) -> list[Path]:
    fig, axes = plt.subplots(1, 3, figsize=(15, 4))
    spec = [(q.PSI, "psi (solid fraction)", paper.PSI_AXIS, paper.PSI_OPTIMUM_PERCENT, "maximum"),
            (q.XI, "xi (roughness / d50)", paper.XI_AXIS, paper.XI_OPTIMUM_PERCENT, "minimum"),
            (q.ALPHA, "alpha (coordination number, pairs within zmax)", paper.ALPHA_AXIS, None, None)]
    for ax, (quantity, label, axis, optimum, kind) in zip(axes, spec):
        _band(ax, *axis)
        if optimum is not None:
            ax.axvline(optimum, color="tab:red", linestyle="--", label=f"paper: {kind} at Psi ~ {optimum:g}%")
        else:
            ax.axvspan(*paper.ALPHA_DIP_PERCENT, color="tab:red", alpha=0.07, label="paper: dip")
        if not _errorbars(ax, sweep_points(runs, "spreading", quantity), "ours"):
            _no_data(ax, f"metric {quantity[0]} at {quantity[1]}")
        ax.set_xlabel("Psi (%)")
        ax.set_ylabel(label)
        _legend(ax)
    fig.suptitle("Figure 13: bed quality against the fine fraction", fontsize=10)
    return _save(fig, out, "fig13_bed_quality")


def fig14e(runs, out: Path) -> list[Path]:
    fig, ax = plt.subplots(figsize=(6.5, 4))
    drawn = _errorbars(ax, sweep_points(runs, "force_ratios", q.LAMBDA), "ours, force-ratio sweep")
    drawn |= _errorbars(ax, sweep_points(runs, "spreading", q.LAMBDA), "ours, spreading sweep")
    ax.axhline(paper.LAMBDA_AT_TRANSITION_MAX, color="tab:red", linestyle="--", label="paper: lambda <~ 2 at the transition")
    ax.axvline(paper.TRANSITION_PERCENT, color="tab:red", alpha=0.5, label="paper: transition Psi ~ 4%")
    if not drawn:
        _no_data(ax, f"metric {q.LAMBDA[0]}")
    ax.set_yscale("log")
    ax.set_xlabel("Psi (%)")
    ax.set_ylabel("lambda = coarse / fine count")
    ax.set_title("Figure 14e: lambda", fontsize=10)
    _legend(ax)
    return _save(fig, out, "fig14e_lambda")


def fig15(runs, out: Path) -> list[Path]:
    fig, ax = plt.subplots(figsize=(6.5, 4))
    _band(ax, *paper.PI_AXIS, x_range=paper.PI_AXIS_PSI)
    if not _errorbars(ax, sweep_points(runs, "spreading", q.PI), "ours, literal Eq. 18-20"):
        _no_data(ax, f"metric {q.PI[0]}")
    # what the literal PI gives for a uniform pattern of the same number of fines: a rise of
    # ours above it is clustering, a rise along it is only N
    _errorbars(ax, sweep_points(runs, "spreading", q.PI_UNIFORM), "uniform pattern, same N", linestyle="--")
    _errorbars(ax, sweep_points(runs, "spreading", q.PI_CORRECTED), "ours, window-corrected (uniform = 1)",
               linestyle=":")
    ax.set_xlabel("Psi (%)")
    ax.set_ylabel("projection index PI")
    ax.set_title("Figure 15: projection index of the fines (paper: rises almost linearly)", fontsize=10)
    _legend(ax)
    return _save(fig, out, "fig15_projection_index")


def fig16(runs, out: Path) -> list[Path]:
    fig, axes = plt.subplots(1, 2, figsize=(12, 4))
    for ax, quantity, label, axis, point in (
            (axes[0], q.GAMMA_F, "gamma_f (force ratio)", paper.GAMMA_F_AXIS, paper.GAMMA_F_AT_TRANSITION),
            (axes[1], q.GAMMA_E, "gamma_e (energy ratio)", paper.GAMMA_E_AXIS, paper.GAMMA_E_AT_TRANSITION)):
        _band(ax, *axis)
        ax.plot([point[0]], [point[1]], **PAPER_POINT)
        if not _errorbars(ax, sweep_points(runs, "force_ratios", quantity), "ours"):
            _no_data(ax, f"metric {quantity[0]} at {quantity[1]}")
        ax.set_xlabel("Psi (%)")
        ax.set_ylabel(label)
        _legend(ax)
    fig.suptitle("Figure 16: force and energy ratios at the start of spreading (paper: linear in Psi)", fontsize=10)
    return _save(fig, out, "fig16_force_energy_ratios")


def fig17(runs, out: Path) -> list[Path]:
    fig, axes = plt.subplots(1, 2, figsize=(12, 4))
    groups: dict = {}
    for r in runs:
        if r.sweep == "spreading" and r.status == "completed":
            groups.setdefault(sweep_x(r), []).append(r)
    drawn = False
    for ax, name, band in ((axes[0], "gamma_f", paper.GAMMA_F_TRAVEL), (axes[1], "gamma_e", paper.GAMMA_E_TRAVEL)):
        ax.axhspan(*band, color="tab:red", alpha=0.15, label="paper: range along the travel")
        for psi in sorted(groups):
            xs, ms, hs = [], [], []
            for k, stage in enumerate(q.TRAVEL_STAGES):
                e = estimate([r.value(name, stage) for r in groups[psi]])
                if e is None:
                    continue
                spacing = groups[psi][0].canonical.get("spreading", {}).get("stage_spacing")
                xs.append(k * spacing * 1e6 if spacing else k)
                ms.append(e.mean)
                hs.append(e.half_width or 0.0)
            if xs:
                ax.errorbar(xs, ms, yerr=hs, marker="o", capsize=2, label=f"Psi = {psi:g}%")
                drawn = True
        if not drawn:
            _no_data(ax, f"metric {name} at stages {q.TRAVEL_STAGES[0]}..{q.TRAVEL_STAGES[-1]}")
        ax.set_xlabel("blade travel (um)")
        ax.set_ylabel(name)
        _legend(ax)
    fig.suptitle("Figure 17: ratios of the pile ahead of the blade along its travel "
                 "(paper: gamma_f ~ constant, gamma_e rises)", fontsize=10)
    return _save(fig, out, "fig17_ratios_along_travel")


def fig18(runs, db_path: Path, out: Path) -> list[Path]:
    fig, axes = plt.subplots(1, 2, figsize=(12, 4))
    ax = axes[0]
    drawn = False
    groups: dict = {}
    for r in runs:
        if r.sweep == "spreading" and r.status == "completed":
            groups.setdefault(sweep_x(r), []).append(r)
    histograms = results.load_series(db_path, *q.REQ_HISTOGRAM)
    for psi in (0.0, 2.0, 4.0):
        series = [histograms[r.run_id] for r in groups.get(psi, []) if r.run_id in histograms]
        if not series:
            continue
        x = np.array(series[0][0]) * 1e6
        rows = np.array([[v if v is not None else np.nan for v in s[1]] for s in series if len(s[0]) == len(x)])
        ax.plot(x, np.nanmean(rows, axis=0), marker=".", label=f"Psi = {psi:g}% ({len(rows)} seeds)")
        drawn = True
    if not drawn:
        _no_data(ax, f"series {q.REQ_HISTOGRAM[0]}")
    ax.set_xlabel("Req (um)")
    ax.set_ylabel("fraction of interactions")
    ax.set_title("(a) Req distribution at the start of spreading", fontsize=9)
    _legend(ax)
    ax = axes[1]
    (x0, y0), (x1, y1) = paper.RBAR_EQ_LINE
    ax.plot([x0, x1], [y0 * 1e6, y1 * 1e6], color="tab:red", linestyle="--", label="paper: ~18.5 to ~14.5 um")
    if not _errorbars(ax, sweep_points(runs, "spreading", q.RBAR_EQ), "ours", scale=1e6):
        _no_data(ax, f"metric {q.RBAR_EQ[0]}")
    ax.set_xlabel("Psi (%)")
    ax.set_ylabel("Rbar_eq (um)")
    ax.set_title("(b) mean equivalent radius (log-normal fit, Eq. 23-24)", fontsize=9)
    _legend(ax)
    fig.suptitle("Figure 18: equivalent radius of the interactions", fontsize=10)
    return _save(fig, out, "fig18_req")


def draw_all(runs, db_path: Path, out: Path) -> dict[str, list[Path]]:
    """Every figure; one that fails is reported by name and the others are still drawn."""
    made, errors = {}, {}
    for name, draw in (("fig05", lambda: fig05(runs, out)), ("fig08", lambda: fig08(runs, db_path, out)),
                       ("fig12", lambda: fig12(runs, out)), ("fig13", lambda: fig13(runs, out)),
                       ("fig14e", lambda: fig14e(runs, out)), ("fig15", lambda: fig15(runs, out)),
                       ("fig16", lambda: fig16(runs, out)), ("fig17", lambda: fig17(runs, out)),
                       ("fig18", lambda: fig18(runs, db_path, out))):
        try:
            made[name] = draw()
        except Exception as e:  # a broken figure must not lose the report
            plt.close("all")
            errors[name] = f"{type(e).__name__}: {e}"
    return made, errors
