"""The paper's figures from the database (and final snapshots for the views), each beside the
paper's values or ranges (paper_values.py), seed means with 95% CIs. PNG and SVG."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import EllipseCollection  # noqa: E402

from fineflow_formats.snapshots import SnapshotError, read_snapshot, snapshot_path  # noqa: E402

from . import db as results  # noqa: E402
from . import paper_values as paper  # noqa: E402
from . import quantities as q  # noqa: E402
from .analysis import repose_powder  # noqa: E402
from .points import PSI_SWEEPS, Point, sweep_points, sweep_x  # noqa: E402
from .stats import estimate  # noqa: E402
from .sweeps import REPOSE_POWDERS, repose_sweep  # noqa: E402

PAPER_STYLE = dict(color="tab:red", alpha=0.15, label="paper (axis range)")
PAPER_POINT = dict(color="tab:red", marker="*", markersize=12, linestyle="none", label="paper")
SPECIES_COLOURS = ["tab:blue", "tab:orange", "tab:green", "tab:purple"]
# the kept runs (pipeline/paper_scale.py): paper-scale core runs, YADE runs
KEPT_STYLE = {"core": dict(color="black", marker="s", label="paper scale, kept runs"),
              "yade": dict(color="tab:purple", marker="D", label="YADE, kept runs")}


class NotRun(Exception):
    """A figure none of whose runs exists: it is not drawn, and the report says so."""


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
    """A panel without data: the reason in words, and no axes (empty axes would suggest a range)."""
    ax.set_axis_off()
    ax.text(0.5, 0.5, what, ha="center", va="center", transform=ax.transAxes, color="grey", wrap=True)


def _study_absent(ax, what: str):
    """A panel drawn from kept runs alone: says, in its legend, that this study's runs are missing."""
    ax.plot([], [], " ", label=f"this study: {what}")


def _errorbars(ax, points: list[Point], label: str, scale: float = 1.0, shift: float = 0.0, **kw) -> bool:
    pts = [p for p in points if p.estimate is not None]
    if not pts:
        return False
    x = np.array([p.x for p in pts], dtype=float) + shift
    y = np.array([p.estimate.mean for p in pts]) * scale
    err = np.array([p.estimate.half_width or 0.0 for p in pts]) * scale
    n = max(p.estimate.n for p in pts)
    kw.setdefault("marker", "o")
    ax.errorbar(x, y, yerr=err, capsize=3, label=f"{label} (mean, 95% CI, n<={n})", **kw)
    for p in pts:  # the seeds themselves, faint
        ax.plot([p.x + shift] * len(p.values), np.array(p.values) * scale, ".", color="grey", alpha=0.4, markersize=3)
    return True


def _kept(ax, kept: dict, quantity, scale: float = 1.0, sweeps=PSI_SWEEPS) -> bool:
    """The kept runs' points of one metric@stage (each solver's, set a little to the right of
    the study's so the intervals do not hide each other); whether any was drawn."""
    drawn = False
    for k, (solver, runs) in enumerate(sorted(kept.items())):
        style = dict(KEPT_STYLE.get(solver, KEPT_STYLE["core"]))
        label = style.pop("label")
        drawn |= _errorbars(ax, sweep_points(runs, sweeps, quantity), label, scale, shift=0.06 * (k + 1),
                            linestyle="none", **style)
    return drawn


def _psi_panel(ax, runs, kept: dict, sweep: str, quantity, label: str, scale: float = 1.0,
               x_max: float = 4.2, **kw) -> bool:
    """This study's points of one metric@stage against Psi, the kept runs' beside them; a panel
    with neither says so instead of drawing axes. Whether anything was drawn."""
    ours = _errorbars(ax, sweep_points(runs, sweep, quantity), label, scale, **kw)
    kept_drawn = _kept(ax, kept, quantity, scale, PSI_SWEEPS if sweep == "force_ratios" else (sweep,))
    if not ours and not kept_drawn:
        _no_data(ax, f"not run\n(no {sweep} run, no kept run with {quantity[0]} at {quantity[1]})")
        return False
    if not ours:
        _study_absent(ax, f"no {sweep} run with {quantity[0]}")
    ax.set_xlim(-0.2, x_max)
    return True


def _band(ax, lo: float, hi: float, scale: float = 1.0, x_range=None):
    if x_range is None:
        ax.axhspan(lo * scale, hi * scale, **PAPER_STYLE)
    else:
        ax.fill_between(x_range, lo * scale, hi * scale, **PAPER_STYLE)


def _has(runs, sweeps, kept: dict | None = None) -> bool:
    """Whether this study (or, given, a kept run) has a completed run of one of the sweeps."""
    sweeps = (sweeps,) if isinstance(sweeps, str) else sweeps
    pool = list(runs) + [r for group in (kept or {}).values() for r in group]
    return any(r.sweep in sweeps and r.status == "completed" for r in pool)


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
    repose = [r for r in runs if r.sweep in ("repose", "repose_fines") and r.status == "completed"]
    if not repose:
        raise NotRun("no repose run (sweeps repose, repose_fines)")
    powders = [p for p in REPOSE_POWDERS if any(repose_powder(r) == p for r in repose)]
    fig, axes = plt.subplots(len(powders), 2, figsize=(11, 4 * len(powders)), squeeze=False)
    for row, powder in zip(axes, powders):
        mine = [r for r in repose if repose_powder(r) == powder]
        # the judged angle, atan(2H/D) (pipeline/analysis.py, _repose_row), and the retained fraction
        pts = sweep_points(mine, repose_sweep(powder), q.REPOSE_ANGLE_2H_D)
        kept = sweep_points(mine, repose_sweep(powder), q.REPOSE_RETAINED)
        for ax, z0 in zip(row, (0.5, 1.0)):
            run = _first_seed(pts, z0)
            angle = next((p.estimate for p in pts if p.x == z0 and p.estimate), None)
            retained = next((p.estimate for p in kept if p.x == z0 and p.estimate), None)
            title = f"{powder}, z0 = {z0:g} nm" + (f": atan(2H/D) {angle.text('{:.3g}')} deg" if angle else "")
            title += f", retained {retained.text('{:.2f}')}" if retained else ""
            if run is None:
                _no_data(ax, f"not run\n({powder} repose at z0 = {z0:g} nm)")
                ax.set_title(title, fontsize=9)
            else:
                _view(ax, run.run_dir, "side", title + f"\n(seed {run.seed}, final)")
    fig.suptitle(f"Figure 5: repose heaps. Paper: {paper.REPOSE_STATEMENT}", fontsize=10)
    return _save(fig, out, "fig05_repose")


def fig08(runs, db_path: Path, out: Path) -> list[Path]:
    tapoff = [r for r in runs if r.sweep == "tapoff" and r.status == "completed"]
    if not tapoff:
        raise NotRun("no tap-off run")
    histograms = results.load_series(db_path, *q.ADHERED_HISTOGRAM)
    tapoff = [r for r in tapoff if r.run_id in histograms]
    fig, ax = plt.subplots(figsize=(6.5, 4))
    if not tapoff:
        _no_data(ax, f"no data (the tap-off runs have no series {q.ADHERED_HISTOGRAM[0]})")
        ax.set_title("Figure 8: size distribution of the adhering particles (tap-off, z0 = 0.7 nm)", fontsize=10)
        return _save(fig, out, "fig08_adhered_sizes")
    for powder in ("pda", "pdb", "pdc"):
        series = [histograms[r.run_id] for r in tapoff if sweep_x(r) == powder]
        if not series:
            continue
        x = np.array(series[0][0]) * 1e6
        rows = [np.array([v if v is not None else np.nan for v in s[1]]) for s in series if len(s[0]) == len(x)]
        est = [estimate(col) for col in np.array(rows).T]
        mean = np.array([e.mean if e else np.nan for e in est])
        hw = np.array([e.half_width or 0.0 if e else 0.0 for e in est])
        ax.plot(x, mean, marker="o", label=f"{powder} (mean of {len(rows)} seeds)")
        ax.fill_between(x, mean - hw, mean + hw, alpha=0.2)
    ax.axvline(paper.ADHERED_MAX_DIAMETER * 1e6, color="tab:red", label="paper: no adhering d > 27 um")
    ax.axvline(paper.ADHERED_BREAK_DIAMETER * 1e6, color="tab:red", linestyle="--", label="paper: break near 20 um")
    ax.set_xlabel("diameter (um)")
    ax.set_ylabel("adhering particles")
    ax.set_title("Figure 8: size distribution of the adhering particles (tap-off, z0 = 0.7 nm)", fontsize=10)
    _legend(ax)
    return _save(fig, out, "fig08_adhered_sizes")


def fig12(runs, out: Path) -> list[Path]:
    if not _has(runs, "spreading"):
        raise NotRun("no spreading run")
    pts = sweep_points(runs, "spreading", q.PSI)
    fig, axes = plt.subplots(3, 2, figsize=(13, 9))
    for row, psi in zip(axes, (0.0, 2.0, 4.0)):
        run = _first_seed(pts, psi)
        for ax, plane in zip(row, ("side", "top")):
            title = f"Psi = {psi:g}%, {plane} view"
            if run is None:
                _no_data(ax, f"not run\n(spreading at Psi = {psi:g}%)")
                ax.set_title(title, fontsize=9)
            else:
                _view(ax, run.run_dir, plane, title + f" (seed {run.seed}, final)")
    fig.suptitle("Figure 12: the spread bed (blue: coarse, orange: fine). Paper: Psi = 4% clumps and moves with the blade",
                 fontsize=10)
    fig.tight_layout()
    return _save(fig, out, "fig12_bed_views")


def fig13(runs, kept: dict, out: Path) -> list[Path]:
    if not _has(runs, "spreading", kept):
        raise NotRun("no spreading run, no kept paper-scale run")
    fig, axes = plt.subplots(1, 3, figsize=(15, 4))
    spec = [(q.PSI, "psi (solid fraction)", paper.PSI_AXIS, paper.PSI_OPTIMUM_PERCENT, "maximum"),
            (q.XI, "xi (roughness / d50)", paper.XI_AXIS, paper.XI_OPTIMUM_PERCENT, "minimum"),
            (q.ALPHA, "alpha (coordination number, pairs within zmax)", paper.ALPHA_AXIS, None, None)]
    for ax, (quantity, label, axis, optimum, kind) in zip(axes, spec):
        if not _psi_panel(ax, runs, kept, "spreading", quantity, "this study"):
            continue
        _band(ax, *axis)
        if optimum is not None:
            ax.axvline(optimum, color="tab:red", linestyle="--", label=f"paper: {kind} at Psi ~ {optimum:g}%")
        else:
            ax.axvspan(*paper.ALPHA_DIP_PERCENT, color="tab:red", alpha=0.07, label="paper: dip")
        ax.set_xlabel("Psi (%)")
        ax.set_ylabel(label)
        _legend(ax)
    fig.suptitle("Figure 13: bed quality against the fine fraction", fontsize=10)
    return _save(fig, out, "fig13_bed_quality")


def fig14e(runs, kept: dict, out: Path) -> list[Path]:
    if not _has(runs, PSI_SWEEPS, kept):
        raise NotRun("no force-ratio or spreading run, no kept paper-scale run")
    fig, ax = plt.subplots(figsize=(6.5, 4))
    drawn = _errorbars(ax, sweep_points(runs, "force_ratios", q.LAMBDA), "this study, force-ratio sweep")
    drawn |= _errorbars(ax, sweep_points(runs, "spreading", q.LAMBDA), "this study, spreading sweep")
    kept_drawn = _kept(ax, kept, q.LAMBDA)
    if not drawn and not kept_drawn:
        _no_data(ax, f"no data (metric {q.LAMBDA[0]}: undefined without fines)")
    else:
        if not drawn:
            _study_absent(ax, "no run with lambda")
        ax.axhline(paper.LAMBDA_AT_TRANSITION_MAX, color="tab:red", linestyle="--",
                   label="paper: lambda <~ 2 at the transition")
        ax.axvline(paper.TRANSITION_PERCENT, color="tab:red", alpha=0.5, label="paper: transition Psi ~ 4%")
        ax.set_yscale("log")
        ax.set_xlabel("Psi (%)")
        ax.set_ylabel("lambda = coarse / fine count")
        _legend(ax)
    ax.set_title("Figure 14e: lambda", fontsize=10)
    return _save(fig, out, "fig14e_lambda")


def fig15(runs, kept: dict, out: Path) -> list[Path]:
    if not _has(runs, "spreading", kept):
        raise NotRun("no spreading run, no kept paper-scale run")
    fig, ax = plt.subplots(figsize=(6.5, 4))
    if _psi_panel(ax, runs, kept, "spreading", q.PI, "this study, literal Eq. 18-20"):
        _band(ax, *paper.PI_AXIS, x_range=paper.PI_AXIS_PSI)
        # what the literal PI gives for a uniform pattern of the same number of fines: a rise of
        # ours above it is clustering, a rise along it is only N
        _errorbars(ax, sweep_points(runs, "spreading", q.PI_UNIFORM), "uniform pattern, same N", linestyle="--")
        _errorbars(ax, sweep_points(runs, "spreading", q.PI_CORRECTED), "this study, window-corrected (uniform = 1)",
                   linestyle=":")
        ax.set_xlabel("Psi (%)")
        ax.set_ylabel("projection index PI")
        _legend(ax)
    ax.set_title("Figure 15: projection index of the fines (paper: rises almost linearly)", fontsize=10)
    return _save(fig, out, "fig15_projection_index")


def fig16(runs, kept: dict, out: Path) -> list[Path]:
    if not _has(runs, "force_ratios") and not _has([], PSI_SWEEPS, kept):
        raise NotRun("no force-ratio run, no kept paper-scale run")
    fig, axes = plt.subplots(1, 2, figsize=(12, 4))
    for ax, quantity, label, axis, point in (
            (axes[0], q.GAMMA_F, "gamma_f (force ratio)", paper.GAMMA_F_AXIS, paper.GAMMA_F_AT_TRANSITION),
            (axes[1], q.GAMMA_E, "gamma_e (energy ratio)", paper.GAMMA_E_AXIS, paper.GAMMA_E_AT_TRANSITION)):
        if not _psi_panel(ax, runs, kept, "force_ratios", quantity, "this study", x_max=20.5):
            continue
        _band(ax, *axis)
        ax.plot([point[0]], [point[1]], **PAPER_POINT)
        ax.set_xlabel("Psi (%)")
        ax.set_ylabel(label)
        _legend(ax)
    fig.suptitle("Figure 16: force and energy ratios at the start of spreading (paper: linear in Psi)", fontsize=10)
    return _save(fig, out, "fig16_force_energy_ratios")


def _travel(ax, runs, name: str, label: str, **kw) -> bool:
    """One line per Psi of a metric's seed means along the blade's travel (deposited, blade_k)."""
    groups: dict = {}
    for r in runs:
        if r.sweep == "spreading" and r.status == "completed":
            groups.setdefault(sweep_x(r), []).append(r)
    drawn = False
    for psi in sorted(groups):
        xs, ms, hs = [], [], []
        spacing = groups[psi][0].canonical.get("spreading", {}).get("stage_spacing")
        for k, stage in enumerate(q.TRAVEL_STAGES):
            e = estimate([r.value(name, stage) for r in groups[psi]])
            if e is None:
                continue
            xs.append(k * spacing * 1e3 if spacing else k)
            ms.append(e.mean)
            hs.append(e.half_width or 0.0)
        if xs:
            ax.errorbar(xs, ms, yerr=hs, capsize=2, label=f"{label}, Psi = {psi:g}%", **kw)
            drawn = True
    return drawn


def fig17(runs, kept: dict, out: Path) -> list[Path]:
    if not _has(runs, "spreading", kept):
        raise NotRun("no spreading run, no kept paper-scale run")
    fig, axes = plt.subplots(1, 2, figsize=(12, 4))
    for ax, name, band in ((axes[0], "gamma_f", paper.GAMMA_F_TRAVEL), (axes[1], "gamma_e", paper.GAMMA_E_TRAVEL)):
        ours = _travel(ax, runs, name, "this study", marker="o")
        others = False
        for solver, group in sorted(kept.items()):
            others |= _travel(ax, group, name, "paper scale, kept" if solver == "core" else "YADE, kept",
                              marker="s" if solver == "core" else "D", linestyle="--")
        if not ours and not others:
            _no_data(ax, f"no data (metric {name} at stages {q.TRAVEL_STAGES[0]}..{q.TRAVEL_STAGES[-1]})")
            continue
        if not ours:
            _study_absent(ax, f"no spreading run with {name} along the travel")
        ax.axhspan(*band, color="tab:red", alpha=0.15, label="paper: range along the travel")
        ax.set_xlabel("blade travel (mm)")
        ax.set_ylabel(name)
        _legend(ax)
    fig.suptitle("Figure 17: ratios of the pile ahead of the blade along its travel "
                 "(paper: gamma_f ~ constant, gamma_e rises)", fontsize=10)
    return _save(fig, out, "fig17_ratios_along_travel")


def fig18(runs, kept: dict, db_path: Path, out: Path) -> list[Path]:
    if not _has(runs, "spreading", kept):
        raise NotRun("no spreading run, no kept paper-scale run")
    fig, axes = plt.subplots(1, 2, figsize=(12, 4))
    ax = axes[0]
    groups: dict = {}
    for r in runs:
        if r.sweep == "spreading" and r.status == "completed":
            groups.setdefault(sweep_x(r), []).append(r)
    histograms = results.load_series(db_path, *q.REQ_HISTOGRAM)
    # this study's only: the kept runs keep their metrics, not their series
    sources = [("this study", "-", {psi: [histograms[r.run_id] for r in g if r.run_id in histograms]
                                    for psi, g in groups.items()})]
    drawn = False
    for label, style, by_psi in sources:
        for psi in sorted(by_psi):
            series = by_psi[psi]
            if not series or (label == "this study" and psi not in (0.0, 2.0, 4.0)):
                continue
            x = np.array(series[0][0]) * 1e6
            rows = np.array([[v if v is not None else np.nan for v in s[1]] for s in series if len(s[0]) == len(x)])
            ax.plot(x, np.nanmean(rows, axis=0), marker=".", linestyle=style,
                    label=f"{label}, Psi = {psi:g}% ({len(rows)} seeds)")
            drawn = True
    if drawn:
        ax.set_xlabel("Req (um)")
        ax.set_ylabel("fraction of interactions")
        _legend(ax)
    else:
        _no_data(ax, f"no data (series {q.REQ_HISTOGRAM[0]})")
    ax.set_title("(a) Req distribution at the start of spreading", fontsize=9)
    ax = axes[1]
    if _psi_panel(ax, runs, kept, "spreading", q.RBAR_EQ, "this study", scale=1e6):
        (x0, y0), (x1, y1) = paper.RBAR_EQ_LINE
        ax.plot([x0, x1], [y0 * 1e6, y1 * 1e6], color="tab:red", linestyle="--", label="paper: ~18.5 to ~14.5 um")
        ax.set_xlabel("Psi (%)")
        ax.set_ylabel("Rbar_eq (um)")
        _legend(ax)
    ax.set_title("(b) mean equivalent radius (log-normal fit, Eq. 23-24)", fontsize=9)
    fig.suptitle("Figure 18: equivalent radius of the interactions", fontsize=10)
    return _save(fig, out, "fig18_req")


def draw_all(runs, db_path: Path, out: Path, kept_runs=(), yade_runs=()):
    """Every figure, with the kept paper-scale and YADE runs (pipeline/paper_scale.py) beside
    this study's: (drawn: name -> paths, errors: name -> why it failed, not run: name -> what
    is missing). A figure none of whose runs exists is not drawn; one that fails is reported by
    name and the others are still drawn."""
    kept = {solver: list(group) for solver, group in (("core", kept_runs), ("yade", yade_runs)) if group}
    made, errors, not_run = {}, {}, {}
    for name, draw in (("fig05", lambda: fig05(runs, out)), ("fig08", lambda: fig08(runs, db_path, out)),
                       ("fig12", lambda: fig12(runs, out)), ("fig13", lambda: fig13(runs, kept, out)),
                       ("fig14e", lambda: fig14e(runs, kept, out)), ("fig15", lambda: fig15(runs, kept, out)),
                       ("fig16", lambda: fig16(runs, kept, out)), ("fig17", lambda: fig17(runs, kept, out)),
                       ("fig18", lambda: fig18(runs, kept, db_path, out))):
        try:
            made[name] = draw()
        except NotRun as e:
            not_run[name] = str(e)
        except Exception as e:  # a broken figure must not lose the report
            plt.close("all")
            errors[name] = f"{type(e).__name__}: {e}"
    return made, errors, not_run
