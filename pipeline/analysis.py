"""From database runs to sweep points: each point's seeds pooled into a mean and a 95% CI, and
the comparison against the paper's values (paper_values.py)."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

from . import paper_values as paper
from . import quantities as q
from .db import Run
from .solvers import same_code_version
from .stats import Estimate, estimate, difference as welch_difference
from .sweeps import REPOSE_POWDERS, repose_sweep


def sweep_x(run: Run):
    """The swept parameter of a run: Psi in percent, z0 in nm, or the tap-off powder's name."""
    if run.sweep in ("spreading", "force_ratios"):
        return round(100.0 * (run.fine_fraction if run.fine_fraction is not None
                              else run.canonical.get("fine_fraction", 0.0)), 6)
    if run.sweep in ("repose", "repose_fines", "escape"):
        z0 = run.z0 if run.z0 is not None else run.canonical.get("materials", {}).get("steel", {}).get("z0")
        return None if z0 is None else round(z0 * 1e9, 6)
    if run.sweep == "tapoff":
        psd = run.canonical.get("powders", {}).get("coarse", {}).get("psd", {})
        return psd.get("name") if isinstance(psd, dict) else psd
    return None


@dataclass
class Point:
    x: object
    estimate: Estimate | None
    values: list
    runs: list


def _completed_by_value(runs: list[Run], sweep: str) -> list[tuple]:
    """The sweep's completed runs grouped by swept value, in the value's order."""
    groups: dict = {}
    for r in runs:
        if r.sweep == sweep and r.status == "completed":
            groups.setdefault(sweep_x(r), []).append(r)
    return [(x, groups[x]) for x in sorted(groups, key=lambda v: (isinstance(v, str), v))]


def sweep_points(runs: list[Run], sweep: str, quantity: tuple[str, str], scale: float = 1.0) -> list[Point]:
    """One point per swept value, ordered by it: the seed values of `quantity`, scaled."""
    out = []
    for x, group in _completed_by_value(runs, sweep):
        values = [r.value(*quantity) for r in group]
        values = [v * scale for v in values if v is not None]
        out.append(Point(x, estimate(values), values, group))
    return out


def select_runs(runs: list[Run], solver: str = "core", code_version: str | None = None) -> list[Run]:
    """The newest completed run of each case by one solver (under code_version if given)."""
    best: dict[str, Run] = {}
    for r in runs:
        if r.solver != solver or r.status != "completed":
            continue
        if code_version is not None and not same_code_version(code_version, r.code_version):
            continue
        best[r.case_id] = r
    return list(best.values())


# --------------------------------------------------------------------------------------------
# The comparison table
REPRODUCED, NOT_REPRODUCED, INCONCLUSIVE = "reproduced", "not reproduced", "inconclusive"
NO_PAPER_SCALE_RUNS = "no paper-scale runs"  # the paper-scale verdict of a row whose metric no paper-scale run has


@dataclass
class Comparison:
    quantity: str
    ours: str
    paper: str
    agree: bool | None        # None: no data, or not decidable
    within_noise: bool | None  # the paper's value lies inside our 95% CI (None: no point value or n < 2)
    note: str = ""
    # the verdict: reproduced / not reproduced / inconclusive, the statistics it rests on (an
    # interval or a slope with its interval), and the runs (scale, seeds per point)
    verdict: str = INCONCLUSIVE
    basis: str = "no data"
    support: str = ""
    paper_scale: str = ""  # the paper-scale reference runs' values of the row's metric (pipeline/paper_scale.py)
    # the same rule applied to the paper-scale reference runs alone: their verdict, its basis and
    # support, and whether the paper's value lies inside their interval (None: not a point value)
    paper_scale_verdict: str = NO_PAPER_SCALE_RUNS
    paper_scale_basis: str = ""
    paper_scale_support: str = ""
    paper_scale_within_noise: bool | None = None


def support(points: list[Point]) -> str:
    """The scale(s) and seeds per point a row rests on, e.g. `smoke, 10 points x 3 seeds`; for
    the paper-scale reference runs the seeds of each Psi, e.g. `paper, Psi 0% x 3 seeds, 3.8% x 2 seeds`."""
    pts = [p for p in points if p.estimate is not None]
    if not pts:
        return ""
    from .paper_scale import PaperScaleRun
    if all(p.runs and all(isinstance(r, PaperScaleRun) for r in p.runs) for p in pts):
        return "paper, " + ", ".join(f"{'Psi ' if k == 0 else ''}{p.x:g}% x {p.estimate.n} seed{'s' if p.estimate.n > 1 else ''}"
                                     for k, p in enumerate(pts))
    scales = sorted({r.scale or "?" for p in pts for r in p.runs})
    seeds = sorted({p.estimate.n for p in pts})
    n = f"{seeds[0]}" if len(seeds) == 1 else f"{seeds[0]}-{seeds[-1]}"
    return f"{'/'.join(scales)}, {len(pts)} point{'s' if len(pts) > 1 else ''} x {n} seed{'s' if seeds[-1] > 1 else ''}"


def _interval(e: Estimate, scale: float = 1.0) -> str:
    if e.half_width is None:
        return f"{e.mean * scale:.4g} (one seed: no interval)"
    return f"95% CI [{e.low * scale:.4g}, {e.high * scale:.4g}]"


def _at(points: list[Point], x: float) -> Point | None:
    for p in points:
        if p.estimate is not None and isinstance(p.x, (int, float)) and abs(p.x - x) < 1e-6:
            return p
    return None


def _fmt(v: float, digits: int = 4) -> str:
    return f"{v:.{digits}g}"


def _in_ci(e: Estimate, value: float) -> bool | None:
    return None if e.half_width is None else abs(e.mean - value) <= e.half_width


def _no_data(name: str, paper_text: str, reason: str) -> Comparison:
    """A row its points cannot judge: inconclusive, and why (the basis)."""
    return Comparison(name, "no data", paper_text, None, None, basis=reason)


def _psi_values(points: list[Point]) -> str:
    n = sum(p.estimate is not None for p in points)
    return f"{n} Psi value{'' if n == 1 else 's'}"


def _point_row(name: str, points: list[Point], x: float, value: float, unit_scale: float, unit: str) -> Comparison:
    p = _at(points, x)
    paper_text = f"{_fmt(value * unit_scale)} {unit}".rstrip() + f" at Psi = {x:g}%"
    if p is None:
        return _no_data(name, paper_text, f"no point at Psi = {x:g}%")
    e = p.estimate
    agree = abs(e.mean - value) <= paper.POINT_TOLERANCE * abs(value)
    ours = Estimate(e.mean * unit_scale, None if e.half_width is None else e.half_width * unit_scale, e.n, None)
    # reproduced: our interval lies inside the paper's value +- the tolerance band; not: it lies
    # outside the band; inconclusive: it straddles the band's edge, or one seed
    band = paper.POINT_TOLERANCE * abs(value)
    verdict = INCONCLUSIVE
    if e.half_width is not None:
        if value - band <= e.low and e.high <= value + band:
            verdict = REPRODUCED
        elif e.high < value - band or e.low > value + band:
            verdict = NOT_REPRODUCED
    basis = (f"{_interval(e, unit_scale)} {unit} against {_fmt((value - band) * unit_scale)}-"
             f"{_fmt((value + band) * unit_scale)} {unit} (paper +-{paper.POINT_TOLERANCE:.0%})").replace("  ", " ")
    return Comparison(name, (ours.text() + f" {unit}").rstrip(), paper_text, agree, _in_ci(e, value),
                      f"agree = within {paper.POINT_TOLERANCE:.0%} of the paper's value", verdict, basis, support([p]))


def _range_row(name: str, points: list[Point], lo: float, hi: float, unit_scale: float = 1.0, unit: str = "",
               x_range: tuple[float, float] | None = None) -> Comparison:
    pts = [p for p in points if p.estimate is not None
           and (x_range is None or x_range[0] - 1e-9 <= p.x <= x_range[1] + 1e-9)]
    paper_text = f"axis {_fmt(lo * unit_scale)}-{_fmt(hi * unit_scale)} {unit}".rstrip()
    if x_range:
        paper_text += f" for Psi {x_range[0]:g}-{x_range[1]:g}%"
    if not pts:
        return _no_data(name, paper_text, "no point" + (f" at Psi {x_range[0]:g}-{x_range[1]:g}%" if x_range else ""))
    means = [p.estimate.mean for p in pts]
    inside = sum(lo <= m <= hi for m in means)
    ours = f"{_fmt(min(means) * unit_scale)} to {_fmt(max(means) * unit_scale)} {unit}".rstrip()
    # reproduced: every point's interval inside the axis; not: some point's interval wholly
    # outside it; otherwise (an interval across an edge, or one seed) inconclusive
    intervals = [p.estimate for p in pts if p.estimate.half_width is not None]
    verdict = INCONCLUSIVE
    if len(intervals) == len(pts) and all(lo <= e.low and e.high <= hi for e in intervals):
        verdict = REPRODUCED
    elif any(e.high < lo or e.low > hi for e in intervals):
        verdict = NOT_REPRODUCED
    within = sum(lo <= e.low and e.high <= hi for e in intervals)
    outside = sum(e.high < lo or e.low > hi for e in intervals)
    basis = (f"per-point 95% CIs: {within} inside the axis, {outside} wholly outside, "
             f"{len(intervals) - within - outside} across an edge"
             + ("" if len(intervals) == len(pts) else f", {len(pts) - len(intervals)} with one seed (no interval)"))
    return Comparison(name, ours + f" ({inside}/{len(means)} points inside)", paper_text, inside == len(means), None,
                      "weak check: the paper's plot axis", verdict, basis, support(pts))


def _relative_row(name: str, points: list[Point], x: float, change: float) -> Comparison:
    base, at = _at(points, 0.0), _at(points, x)
    paper_text = f"{change:+.2%} vs Psi = 0 at Psi = {x:g}%"
    if base is None or at is None:
        missing = " and ".join(f"Psi = {v:g}%" for v, p in ((0.0, base), (x, at)) if p is None)
        return _no_data(name, paper_text, f"no point at {missing}")
    # the change relative to Psi = 0 and its 95% interval: the Welch interval of the difference
    # of the means, over Psi = 0's mean
    change_of_means, half_width = welch_difference(base.estimate, at.estimate)
    rel = change_of_means / base.estimate.mean
    noise = None if half_width is None else half_width / abs(base.estimate.mean)
    agree = (rel > 0) == (change > 0)
    ours = f"{rel:+.2%}" + (f" ± {noise:.2%}" if noise is not None else "")
    # not reproduced: the interval excludes the paper's change (its sign or its size);
    # reproduced: it holds the paper's change and excludes 0; inconclusive: it holds both (or
    # one seed)
    verdict = INCONCLUSIVE
    if noise is not None:
        if abs(rel - change) > noise:
            verdict = NOT_REPRODUCED
        elif abs(rel) > noise:
            verdict = REPRODUCED
    basis = ("one seed: no interval" if noise is None
             else f"change 95% interval [{rel - noise:+.2%}, {rel + noise:+.2%}] (Welch, the two points' seeds)")
    return Comparison(name, ours, paper_text, agree, None if noise is None else abs(rel - change) <= noise,
                      "agree = same sign; verdict: whether the interval holds the paper's change", verdict, basis, support([base, at]))


def _optimum_row(name: str, points: list[Point], target: float, maximum: bool) -> Comparison:
    pts = [p for p in points if p.estimate is not None and 0.0 <= p.x <= 4.0]
    paper_text = f"{'maximum' if maximum else 'minimum'} at Psi ~ {target:g}%"
    if len(pts) < 3:
        return _no_data(name, paper_text, f"{_psi_values(pts)} in Psi 0-4%: an optimum needs 3")
    best = (max if maximum else min)(pts, key=lambda p: p.estimate.mean)
    # does the optimum stand out of the noise against the baseline (docs/study.md asks this)?
    base = _at(pts, 0.0)
    stands_out = None
    if base is not None and best is not base and best.estimate.half_width is not None and base.estimate.half_width is not None:
        gap = best.estimate.mean - base.estimate.mean
        stands_out = abs(gap) > math.hypot(best.estimate.half_width, base.estimate.half_width)
    note = {None: "", True: "optimum stands out of the seed noise vs Psi = 0",
            False: "optimum is within the seed noise vs Psi = 0"}[stands_out]
    located = abs(best.x - target) <= paper.OPTIMUM_TOLERANCE_PERCENT
    # an optimum counts only where it stands out of the noise against Psi = 0
    verdict = INCONCLUSIVE if not stands_out else (REPRODUCED if located else NOT_REPRODUCED)
    basis = ("one seed or no baseline: no interval" if stands_out is None else
             f"optimum minus Psi = 0: {gap:+.3g}, against the combined 95% half-widths {math.hypot(best.estimate.half_width, base.estimate.half_width):.3g}")
    return Comparison(name, f"{'maximum' if maximum else 'minimum'} at Psi = {best.x:g}%", paper_text,
                      located, None, note, verdict, basis, support(pts))


def _slope_row(name: str, points: list[Point], sign: int, paper_text: str,
               x_range: tuple[float, float] | None = None) -> Comparison:
    pts = [p for p in points if p.estimate is not None and isinstance(p.x, (int, float))
           and (x_range is None or x_range[0] - 1e-9 <= p.x <= x_range[1] + 1e-9)]
    if len(pts) < 3:
        where = f" in Psi {x_range[0]:g}-{x_range[1]:g}%" if x_range else ""
        return _no_data(name, paper_text, f"{_psi_values(pts)}{where}: a slope needs 3")
    xs = [p.x for p in pts for _ in p.values]
    ys = [v for p in pts for v in p.values]
    from scipy import stats as st
    fit = st.linregress(xs, ys)
    t = st.t.ppf(0.975, max(1, len(xs) - 2))
    significant = abs(fit.slope) > t * fit.stderr if fit.stderr > 0 else True
    agree = (fit.slope > 0) == (sign > 0) and significant
    verdict = INCONCLUSIVE if not significant else (REPRODUCED if agree else NOT_REPRODUCED)
    basis = (f"least-squares slope over {len(xs)} runs: {fit.slope:.3g} per %, 95% CI "
             f"[{fit.slope - t * fit.stderr:.3g}, {fit.slope + t * fit.stderr:.3g}]")
    return Comparison(name, f"slope {fit.slope:.3g} ± {t * fit.stderr:.2g} per % (r = {fit.rvalue:.2f})", paper_text,
                      agree, None, "agree = slope of the paper's sign, beyond its 95% CI", verdict, basis, support(pts))


def difference_points(runs: list[Run], sweep: str, a: tuple[str, str], b: tuple[str, str]) -> list[Point]:
    """Like sweep_points for the per-run difference a - b (both measured on the same run)."""
    out = []
    for x, group in _completed_by_value(runs, sweep):
        values = [r.value(*a) - r.value(*b) for r in group if r.value(*a) is not None and r.value(*b) is not None]
        out.append(Point(x, estimate(values), values, group))
    return out


def _beside(row: Comparison, label: str, points: list[Point], scale: float = 1.0, unit: str = "") -> Comparison:
    """Our other variant of the quantity, shown beside the compared one (not compared)."""
    means = [p.estimate.mean * scale for p in points if p.estimate is not None]
    if means:
        row.ours += f"; {label}: {_fmt(min(means))} to {_fmt(max(means))} {unit}".rstrip()
    return row


# How the paper-scale column prints a metric: (scale, unit); the others as they are.
PAPER_SCALE_UNITS = {q.RBAR_EQ: (1e6, "um")}


@dataclass(frozen=True)
class Difference:
    """The per-run difference a - b of two metrics measured on the same run."""
    a: tuple[str, str]
    b: tuple[str, str]


@dataclass(frozen=True)
class Row:
    """One row of the comparison. `judge(name, *points)` gives the row (values, verdict, its basis
    and support) from one list of points per quantity, whoever ran the points: it is called with
    the study's points and again with the paper-scale reference runs' (pipeline/paper_scale.py)."""
    name: str
    judge: Callable[..., Comparison]
    sweep: str                            # the study's sweep the points come from
    quantities: tuple                     # (metric, stage) or a Difference, one list of points each
    fallback_sweep: str | None = None     # read when `sweep` has no points (lambda: force ratios, else spreading)
    select: Callable[[Run], bool] | None = None  # the study's runs of the row (repose: one powder's)
    beside: tuple = ()                    # (label, quantity, unit scale, unit, at Psi or None): ours only, not judged


def study_points(runs: list[Run], row: Row) -> list[list[Point]]:
    """The study's points of each of the row's quantities: one point per swept value, its seeds pooled."""
    mine = [r for r in runs if row.select is None or row.select(r)]

    def of(sweep: str, quantity) -> list[Point]:
        if isinstance(quantity, Difference):
            return difference_points(mine, sweep, quantity.a, quantity.b)
        return sweep_points(mine, sweep, quantity)

    return [of(row.sweep, qty) or (of(row.fallback_sweep, qty) if row.fallback_sweep else []) for qty in row.quantities]


def paper_scale_points(paper_scale_runs: list, row: Row) -> list[list[Point]]:
    """The paper-scale reference runs' points of each of the row's quantities: one point per Psi."""
    from . import paper_scale
    return [paper_scale.points(paper_scale_runs, qty.a, minus=qty.b) if isinstance(qty, Difference)
            else paper_scale.points(paper_scale_runs, qty) for qty in row.quantities]


def comparison_table(runs: list[Run], paper_scale_runs: list | None = None) -> list[Comparison]:
    """The comparison with the paper: each row judged on the study's runs and, by the same
    rule, on the paper-scale reference runs (pipeline/paper_scale.py) alone, which also fill the
    rows' paper-scale column."""
    from .paper_scale import column
    out = []
    for row in ROWS:
        c = row.judge(row.name, *study_points(runs, row))
        for label, quantity, unit_scale, unit, at_x in row.beside:
            pts = sweep_points(runs, row.sweep, quantity)
            _beside(c, label, [p for p in pts if at_x is None or p.x == at_x], unit_scale, unit)
        # the paper-scale runs' values of the row's (first) metric, on every row that reads one
        plain = [qty for qty in row.quantities if not isinstance(qty, Difference)]
        if paper_scale_runs and plain:
            c.paper_scale = column(paper_scale_runs, plain[0], *PAPER_SCALE_UNITS.get(plain[0], (1.0, "")))
        _judge_at_paper_scale(c, row, paper_scale_runs or [])
        out.append(c)
    return out


def _judge_at_paper_scale(c: Comparison, row: Row, paper_scale_runs: list) -> None:
    """The row's verdict on the paper-scale runs alone (the same judge as the study's), or
    NO_PAPER_SCALE_RUNS when none has the row's metric."""
    points = paper_scale_points(paper_scale_runs, row)
    if not any(p.estimate is not None for pts in points for p in pts):
        return
    judged = row.judge(row.name, *points)
    c.paper_scale_verdict, c.paper_scale_basis = judged.verdict, judged.basis
    # a row its points cannot judge still names the runs there are
    c.paper_scale_support = judged.support or support([p for pts in points for p in pts])
    c.paper_scale_within_noise = judged.within_noise


def _lambda_row(name: str, points: list[Point]) -> Comparison:
    p = _at(points, paper.TRANSITION_PERCENT)
    paper_text = f"lambda <~ {paper.LAMBDA_AT_TRANSITION_MAX:g} at the transition (Psi = {paper.TRANSITION_PERCENT:g}%)"
    if p is None:
        return _no_data(name, paper_text, f"no point at Psi = {paper.TRANSITION_PERCENT:g}%")
    bound = paper.LAMBDA_AT_TRANSITION_MAX * (1 + paper.POINT_TOLERANCE)
    e = p.estimate
    verdict = INCONCLUSIVE
    if e.half_width is not None:
        verdict = REPRODUCED if e.high <= bound else (NOT_REPRODUCED if e.low > bound else INCONCLUSIVE)
    return Comparison(name, e.text(), paper_text, e.mean <= bound, None,
                      f"agree = at most {paper.LAMBDA_AT_TRANSITION_MAX:g} + {paper.POINT_TOLERANCE:.0%}", verdict,
                      f"{_interval(e)} against <= {bound:.3g}", support([p]))


def _comoving_row(name: str, points: list[Point]) -> Comparison:
    paper_text = f"jump at Psi ~ {paper.TRANSITION_PERCENT:g}% (pile clumps, moves with the blade)"
    pts = [p for p in points if p.estimate is not None]
    if len(pts) < 2:
        return _no_data(name, paper_text, f"{_psi_values(pts)}: a jump needs 2")
    jumps = [(b.estimate.mean - a.estimate.mean, b.x, a, b) for a, b in zip(pts, pts[1:])]
    size, where, a, b = max(jumps, key=lambda j: j[0])
    located = abs(where - paper.TRANSITION_PERCENT) <= paper.OPTIMUM_TOLERANCE_PERCENT
    _, hw = welch_difference(a.estimate, b.estimate)
    # a jump counts only where it stands out of the noise of its two points
    verdict = INCONCLUSIVE if hw is None or size <= hw else (REPRODUCED if located else NOT_REPRODUCED)
    basis = ("one seed: no interval" if hw is None else
             f"largest rise {size:.3g}, 95% half-width of the difference {hw:.3g} (Welch)")
    return Comparison(name, f"largest rise {size:.3g} at Psi = {where:g}%", paper_text,
                      located, None, "agree = the largest rise between neighbouring points is at the transition",
                      verdict, basis, support(pts))


def repose_powder(run: Run) -> str:
    """The repose case's powder: the name of its coarse table (`baseline`, `fines`, `pda45`)."""
    psd = run.canonical.get("powders", {}).get("coarse", {}).get("psd", {})
    return (psd.get("name") if isinstance(psd, dict) else psd) or "baseline"


def _repose_row(name: str, angle_points: list[Point], fitted_points: list[Point], kept_points: list[Point]) -> Comparison:
    """Fig. 5 for one powder, from its points by z0 of atan(2H/D), the profile fit's angle and
    the retained fraction: z0 = 0.5 nm clumps (a steeper heap, more of the powder left
    standing in the cylinder's footprint) and 1.0 nm flows. The angle judged is atan(2H/D): a
    clumped heap of fines is a plug with few profile bins between 10% and 90% of its height, so
    the line fit there is the noisier measure; the fit is reported beside it. Reproduced when
    both atan(2H/D) and the retained fraction are higher at 0.5 nm beyond the seed noise."""
    def by_z0(points):
        return {p.x: p for p in points if p.estimate is not None}

    angle, fitted, kept = by_z0(angle_points), by_z0(fitted_points), by_z0(kept_points)
    if 0.5 not in angle or 1.0 not in angle:
        return _no_data(name, paper.REPOSE_STATEMENT, "no point at z0 = 0.5 and 1.0 nm")
    measures = (("angle atan(2H/D)", angle, "{:.3g}", True), ("retained fraction", kept, "{:.3g}", True),
                ("angle (fit, not judged)", fitted, "{:.3g}", False))
    signs, parts, ours = [], [], []
    for label, pts, fmt, judged in measures:
        if 0.5 not in pts or 1.0 not in pts:
            continue
        a, b = pts[0.5].estimate, pts[1.0].estimate
        d, hw = welch_difference(b, a)  # value at 0.5 nm minus value at 1.0 nm
        if judged:
            signs.append(None if hw is None or abs(d) <= hw else d > 0)
        parts.append(f"{label} 0.5 - 1.0 nm: {d:+.3g}" + ("" if hw is None else f" ± {hw:.2g} (95%, Welch)"))
        ours.append(f"{label} {a.text(fmt)} vs {b.text(fmt)}")
    if signs and all(s is True for s in signs):
        verdict = REPRODUCED
    elif any(s is False for s in signs):
        verdict = NOT_REPRODUCED
    else:
        verdict = INCONCLUSIVE
    return Comparison(name, "; ".join(ours), paper.REPOSE_STATEMENT, bool(signs) and signs[0] is not False, None,
                      "agree = steeper heap (atan(2H/D)) at 0.5 nm; reproduced = steeper and more retained, beyond the noise",
                      verdict, "; ".join(parts), support([angle[0.5], angle[1.0]]))


def _critical_radius_row(name: str, pts: list[Point]) -> Comparison:
    z0, r = paper.CRITICAL_RADIUS_EQ12
    paper_text = f"z0 <= {z0 * 1e9:g} nm for r = {r * 1e6:g} um (Eq. 12)"
    if not pts or pts[0].estimate is None:
        return _no_data(name, paper_text, "no escape run")
    p = pts[0]
    value = p.estimate.mean
    agree = abs(value - r) <= paper.POINT_TOLERANCE * r
    return Comparison(name, f"{value * 1e6:.4g} um at z0 = {p.x:g} nm", paper_text,
                      agree, None, "deterministic (one run); the paper's r is at z0 = 0.71 nm, ours at the swept z0",
                      REPRODUCED if agree else NOT_REPRODUCED,
                      f"deterministic: {value * 1e6:.4g} um against {r * 1e6:g} um +-{paper.POINT_TOLERANCE:.0%}", support([p]))


def _critical_radius_analytic_row(name: str, pts: list[Point]) -> Comparison:
    """Not the paper's number but its equation: the simulated escape radius against Eq. 12's
    inverse (docs/study.md asks for 2%)."""
    paper_text = f"Eq. 12 (the paper's calibration), inverted at our z0"
    if not pts or pts[0].estimate is None:
        return _no_data(name, paper_text, "no escape run")
    err = pts[0].estimate.mean
    agree = abs(err) <= paper.ESCAPE_TOLERANCE
    return Comparison(name, f"{err:+.3%} from the analytic radius", paper_text,
                      agree, None, f"agree = within {paper.ESCAPE_TOLERANCE:.0%} (the bisection brackets the radius)",
                      REPRODUCED if agree else NOT_REPRODUCED,
                      f"deterministic: {err:+.3%} against +-{paper.ESCAPE_TOLERANCE:.0%}", support(pts[:1]))


def _adhered_row(name: str, points: list[Point]) -> Comparison:
    pts = [p for p in points if p.estimate is not None]
    paper_text = f"no adhering particle with d > {paper.ADHERED_MAX_DIAMETER * 1e6:g} um"
    if not pts:
        return _no_data(name, paper_text, "no tap-off run")
    worst = max(max(p.values) for p in pts)
    text = ", ".join(f"{p.x}: {p.estimate.mean * 1e6:.3g} um" for p in pts)
    bound = paper.ADHERED_MAX_DIAMETER * (1 + paper.POINT_TOLERANCE)
    agree = worst <= bound
    # a bound on every seed: one seed beyond it refutes; all within, over >= 2 seeds a point, reproduces
    seeds = min(p.estimate.n for p in pts)
    verdict = NOT_REPRODUCED if not agree else (REPRODUCED if seeds >= 2 else INCONCLUSIVE)
    return Comparison(name, text, paper_text, agree, None,
                      f"agree = every seed at most {paper.ADHERED_MAX_DIAMETER * 1e6:g} um + {paper.POINT_TOLERANCE:.0%}",
                      verdict, f"the largest over {sum(len(p.values) for p in pts)} runs: {worst * 1e6:.3g} um against "
                      f"<= {bound * 1e6:.3g} um", support(pts))


def _repose_rows() -> list[Row]:
    return [Row(f"repose {powder}, z0 0.5 vs 1.0 nm (Fig. 5)", _repose_row, repose_sweep(powder),
                (q.REPOSE_ANGLE_2H_D, q.REPOSE_ANGLE, q.REPOSE_RETAINED),
                select=lambda r, powder=powder: repose_powder(r) == powder)
            for powder in REPOSE_POWDERS]


# The comparison table's rows, in order: each names its points and the rule that judges them.
_S, _F = "spreading", "force_ratios"
ROWS: list[Row] = [
    Row("psi (Fig. 13a)", lambda n, p: _range_row(n, p, *paper.PSI_AXIS), _S, (q.PSI,)),
    Row("psi optimum (Fig. 13a)", lambda n, p: _optimum_row(n, p, paper.PSI_OPTIMUM_PERCENT, True), _S, (q.PSI,)),
    Row("psi change at the optimum (Fig. 13a)",
        lambda n, p: _relative_row(n, p, paper.PSI_OPTIMUM_PERCENT, paper.PSI_GAIN_AT_OPTIMUM), _S, (q.PSI,)),
    Row("psi change at Psi = 3.8% (Fig. 13a)", lambda n, p: _relative_row(n, p, 3.8, paper.PSI_CHANGE_AT_3P8), _S, (q.PSI,)),
    Row("xi (Fig. 13b)", lambda n, p: _range_row(n, p, *paper.XI_AXIS), _S, (q.XI,),
        beside=(("coverage", q.COVERAGE, 1.0, "", None),)),
    Row("xi optimum (Fig. 13b)", lambda n, p: _optimum_row(n, p, paper.XI_OPTIMUM_PERCENT, False), _S, (q.XI,)),
    Row("xi change at the optimum (Fig. 13b)",
        lambda n, p: _relative_row(n, p, paper.XI_OPTIMUM_PERCENT, paper.XI_CHANGE_AT_OPTIMUM), _S, (q.XI,)),
    Row("alpha within zmax (Fig. 13c)", lambda n, p: _range_row(n, p, *paper.ALPHA_AXIS), _S, (q.ALPHA,),
        beside=(("overlap-only (not compared)", q.ALPHA_OVERLAP, 1.0, "", None),)),
    Row("PI literal (Fig. 15)", lambda n, p: _range_row(n, p, *paper.PI_AXIS, x_range=paper.PI_AXIS_PSI), _S, (q.PI,),
        beside=(("uniform pattern of the same N", q.PI_UNIFORM, 1.0, "", None),
                ("window-corrected (not compared)", q.PI_CORRECTED, 1.0, "", None))),
    Row("PI trend (Fig. 15)", lambda n, p: _slope_row(n, p, +1, "rises almost linearly", paper.PI_AXIS_PSI), _S, (q.PI,)),
    Row("PI trend beyond a uniform pattern of the same N (Fig. 15)",
        lambda n, p: _slope_row(n, p, +1, "the rise is clustering, not the number of fines", paper.PI_AXIS_PSI),
        _S, (Difference(q.PI, q.PI_UNIFORM),)),
    Row("gamma_f (Fig. 16a)", lambda n, p: _range_row(n, p, *paper.GAMMA_F_AXIS), _F, (q.GAMMA_F,)),
    Row("gamma_f at the transition (Fig. 16a)",
        lambda n, p: _point_row(n, p, *paper.GAMMA_F_AT_TRANSITION, 1.0, ""), _F, (q.GAMMA_F,)),
    Row("gamma_f trend (Fig. 16a)", lambda n, p: _slope_row(n, p, +1, "linear, rising"), _F, (q.GAMMA_F,)),
    Row("gamma_e (Fig. 16b)", lambda n, p: _range_row(n, p, *paper.GAMMA_E_AXIS), _F, (q.GAMMA_E,)),
    Row("gamma_e at the transition (Fig. 16b)",
        lambda n, p: _point_row(n, p, *paper.GAMMA_E_AT_TRANSITION, 1.0, ""), _F, (q.GAMMA_E,)),
    Row("gamma_e trend (Fig. 16b)", lambda n, p: _slope_row(n, p, +1, "linear, rising"), _F, (q.GAMMA_E,)),
    Row("Rbar_eq at Psi = 0 (Fig. 18b)", lambda n, p: _point_row(n, p, *paper.RBAR_EQ_LINE[0], 1e6, "um"), _S, (q.RBAR_EQ,),
        beside=(("pairs and bed (not compared)", q.RBAR_EQ_WITH_BED, 1e6, "um", 0.0),)),
    Row("Rbar_eq at Psi = 4% (Fig. 18b)", lambda n, p: _point_row(n, p, *paper.RBAR_EQ_LINE[1], 1e6, "um"), _S, (q.RBAR_EQ,)),
    Row("Rbar_eq trend (Fig. 18b)", lambda n, p: _slope_row(n, p, -1, "falls linearly"), _S, (q.RBAR_EQ,)),
    Row("lambda at the transition (Fig. 14e)", _lambda_row, _F, (q.LAMBDA,), fallback_sweep=_S),
    Row("co-moving fraction (transition)", _comoving_row, _S, (q.COMOVING,)),
    *_repose_rows(),
    Row("critical radius, escape test (Eq. 12)", _critical_radius_row, "escape", (q.CRITICAL_RADIUS,)),
    Row("escape radius vs Eq. 12", _critical_radius_analytic_row, "escape", (q.CRITICAL_RADIUS_ERROR,)),
    Row("largest adhering diameter (Fig. 8)", _adhered_row, "tapoff", (q.ADHERED_MAX_DIAMETER,)),
]
