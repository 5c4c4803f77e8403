"""The comparison against the paper's values (paper_values.py), each row judged on sweep points
(points.py: each point's seeds pooled into a mean and a 95% CI)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

from . import paper_values as paper
from . import quantities as q
from .db import Run
from .paper_scale import column
from .points import Point, difference_points, sweep_points
from .solvers import same_code_version
from .stats import Estimate, difference as welch_difference
from .sweeps import REPOSE_POWDERS, repose_sweep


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
REPRODUCED, NOT_REPRODUCED, INCONCLUSIVE, NOT_RUN = "reproduced", "not reproduced", "inconclusive", "not run"
VERDICTS = (REPRODUCED, NOT_REPRODUCED, INCONCLUSIVE, NOT_RUN)


@dataclass
class Comparison:
    """One row: one claim of the paper judged on one set of runs. Its verdict, agree and note
    are set together by `_judged` alone, so they cannot disagree."""
    quantity: str
    ours: str              # our values, with what is shown beside them (not judged)
    paper: str
    verdict: str           # reproduced / not reproduced / inconclusive / not run
    basis: str             # the statistics the verdict rests on (not run: what is missing)
    support: str = ""      # the runs: scale, points x seeds
    note: str = ""         # the rule, and for an inconclusive row which way the estimate leans
    value: str = ""        # the judged statistic alone, short (the bottom line's cell)
    scales: tuple = ()     # the scales of the runs judged
    paper_scale: str = ""  # the kept paper-scale runs' values of the row's metric (pipeline/paper_scale.py)
    at_paper_scale: "Comparison | None" = None  # the same row judged on the kept paper-scale runs alone
    from_yade: "Comparison | None" = None       # ... and on the kept YADE runs alone
    points: list = field(default_factory=list, repr=False, compare=False)  # the points judged

    @property
    def agree(self) -> bool | None:
        """yes for reproduced, no for not reproduced, undecided otherwise: the verdict's own word."""
        return {REPRODUCED: True, NOT_REPRODUCED: False}.get(self.verdict)


def _judged(name: str, paper_text: str, verdict: str, basis: str, points: list, rule: str, ours: str,
            value: str | None = None, lean: bool | None = None, remark: str = "") -> Comparison:
    """The one place a row's verdict, agree and note are decided. `rule` says when the row is
    reproduced and when not; `lean` whether the point estimate lies on the paper's side, said
    only of an inconclusive row (it decides nothing); `remark` adds what the verdict does not
    rest on."""
    if verdict not in VERDICTS:
        raise ValueError(f"verdict {verdict!r}: allowed {', '.join(VERDICTS)}")
    note = rule
    if verdict == INCONCLUSIVE and lean is not None:
        note += ("; inconclusive, though the estimate leans towards the paper" if lean
                 else "; inconclusive, though the estimate leans against the paper")
    if remark:
        note += "; " + remark
    pts = [p for p in points if p is not None and p.estimate is not None]
    return Comparison(name, ours, paper_text, verdict, basis, support(pts), note,
                      ours if value is None else value, tuple(sorted({r.scale or "?" for p in pts for r in p.runs})),
                      points=pts)


def _not_run(name: str, paper_text: str, reason: str) -> Comparison:
    """A row whose rule lacks runs: not run, and what is missing (the basis)."""
    return _judged(name, paper_text, NOT_RUN, reason, [], "", "not run")


def _ran_at(points: list[Point], x: float) -> Point | None:
    for p in points:
        if isinstance(p.x, (int, float)) and abs(p.x - x) < 1e-6:
            return p
    return None


def _lacking(name: str, paper_text: str, points: list[Point], xs: tuple, unit: str = "Psi = {:g}%") -> Comparison:
    """A row that needs points at `xs` and lacks some: not run where a point has no completed
    run; inconclusive where its runs ran but give no value of the metric."""
    missing = [x for x in xs if _at(points, x) is None]
    unrun = [x for x in missing if _ran_at(points, x) is None]
    if unrun:
        return _not_run(name, paper_text, "no completed run at " + " and ".join(unit.format(x) for x in unrun))
    ran = [_ran_at(points, x) for x in missing]
    return _judged(name, paper_text, INCONCLUSIVE, "; ".join(
        f"the {len(p.runs)} run{'s' if len(p.runs) > 1 else ''} at {unit.format(p.x)} give no value" for p in ran),
        ran, "", "no value")


def _too_few(name: str, paper_text: str, points: list[Point], need: int, what: str, where: str = "",
             noun: str = "Psi value") -> Comparison | None:
    """None when `need` points have values; else not run (fewer swept values were run) or
    inconclusive (they ran, but fewer give a value)."""
    valued = [p for p in points if p.estimate is not None]
    if len(valued) >= need:
        return None
    ran = f"{len(points)} {noun}{'' if len(points) == 1 else 's'} run{where}"
    if len(points) < need:
        return _not_run(name, paper_text, f"{ran}: {what} needs {need}")
    return _judged(name, paper_text, INCONCLUSIVE, f"{ran}, {len(valued)} with a value: {what} needs {need}",
                   valued, "", "no value")


def _x_label(run, x, first: bool) -> str:
    if run.sweep in ("spreading", "force_ratios"):
        return f"{'Psi ' if first else ''}{x:g}%"
    if isinstance(x, (int, float)):
        return f"{'z0 ' if first else ''}{x:g} nm"
    return str(x)


def support(points: list[Point], kept: bool = False) -> str:
    """The scale(s) and seeds per point a row rests on, e.g. `smoke, 10 points x 3 seeds`; for
    kept runs (pipeline/paper_scale.py) the seeds of each point, e.g. `paper, Psi 0% x 3 seeds,
    3.8% x 2 seeds` (`YADE, paper, ...` for YADE's)."""
    pts = [p for p in points if p.estimate is not None]
    if not pts:
        return ""
    scales = sorted({r.scale or "?" for p in pts for r in p.runs})
    if kept:
        yade = all(r.solver == "yade" for p in pts for r in p.runs)
        return (("YADE, " if yade else "") + "/".join(scales) + ", " +
                ", ".join(f"{_x_label(p.runs[0], p.x, k == 0)} x {p.estimate.n} seed{'s' if p.estimate.n > 1 else ''}"
                          for k, p in enumerate(pts)))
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


def _point_row(name: str, points: list[Point], x: float, value: float, unit_scale: float, unit: str) -> Comparison:
    p = _at(points, x)
    paper_text = f"{_fmt(value * unit_scale)} {unit}".rstrip() + f" at Psi = {x:g}%"
    if p is None:
        return _lacking(name, paper_text, points, (x,))
    e = p.estimate
    band = paper.POINT_TOLERANCE * abs(value)
    ours = (Estimate(e.mean * unit_scale, None if e.half_width is None else e.half_width * unit_scale, e.n, None).text()
            + f" {unit}").rstrip()
    # reproduced: our interval lies inside the paper's value +- the tolerance band; not: it lies
    # outside the band; inconclusive: it straddles the band's edge, or one seed
    verdict = INCONCLUSIVE
    if e.half_width is not None:
        if value - band <= e.low and e.high <= value + band:
            verdict = REPRODUCED
        elif e.high < value - band or e.low > value + band:
            verdict = NOT_REPRODUCED
    basis = (f"{_interval(e, unit_scale)} {unit} against {_fmt((value - band) * unit_scale)}-"
             f"{_fmt((value + band) * unit_scale)} {unit} (paper ±{paper.POINT_TOLERANCE:.0%})").replace("  ", " ")
    # whether the paper's value lies inside our interval is not the rule (the paper's numbers
    # are single realisations read from figures): said beside it, in words that cannot read as
    # a second verdict
    remark = ""
    if e.half_width is not None:
        off = (e.mean - value) / value
        remark = ("the paper's value lies inside our interval" if abs(e.mean - value) <= e.half_width else
                  f"our mean is {off:+.1%} from the paper's value, which lies outside our interval")
    return _judged(name, paper_text, verdict, basis, [p],
                   f"reproduced when our 95% interval lies within the paper's value ±{paper.POINT_TOLERANCE:.0%}, "
                   "not reproduced when it lies wholly outside", ours, lean=abs(e.mean - value) <= band, remark=remark)


def _range_row(name: str, points: list[Point], lo: float, hi: float, unit_scale: float = 1.0, unit: str = "",
               x_range: tuple[float, float] | None = None) -> Comparison:
    where = (lambda p: x_range is None or x_range[0] - 1e-9 <= p.x <= x_range[1] + 1e-9)
    paper_text = f"axis {_fmt(lo * unit_scale)}-{_fmt(hi * unit_scale)} {unit}".rstrip()
    if x_range:
        paper_text += f" for Psi {x_range[0]:g}-{x_range[1]:g}%"
    short = _too_few(name, paper_text, [p for p in points if isinstance(p.x, (int, float)) and where(p)], 1,
                     "the axis check", f" in Psi {x_range[0]:g}-{x_range[1]:g}%" if x_range else "")
    if short:
        return short
    pts = [p for p in points if p.estimate is not None and where(p)]
    means = [p.estimate.mean for p in pts]
    inside = sum(lo <= m <= hi for m in means)
    value = f"{_fmt(min(means) * unit_scale)} to {_fmt(max(means) * unit_scale)} {unit}".rstrip()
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
    return _judged(name, paper_text, verdict, basis, pts,
                   "a weak check (the paper's plot axis): reproduced when every point's 95% interval lies inside "
                   "the axis, not reproduced when one lies wholly outside", value + f" ({inside}/{len(means)} points inside)",
                   value=value, lean=inside == len(means))


def _relative_row(name: str, points: list[Point], x: float, change: float) -> Comparison:
    base, at = _at(points, 0.0), _at(points, x)
    paper_text = f"{change:+.2%} vs Psi = 0 at Psi = {x:g}%"
    if base is None or at is None:
        return _lacking(name, paper_text, points, (0.0, x))
    # the change relative to Psi = 0 and its 95% interval: the Welch interval of the difference
    # of the means, over Psi = 0's mean
    change_of_means, half_width = welch_difference(base.estimate, at.estimate)
    rel = change_of_means / base.estimate.mean
    noise = None if half_width is None else half_width / abs(base.estimate.mean)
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
    return _judged(name, paper_text, verdict, basis, [base, at],
                   "reproduced when the change's 95% interval holds the paper's change and excludes 0, not "
                   "reproduced when it excludes the paper's change", ours, lean=(rel > 0) == (change > 0))


def _optimum_row(name: str, points: list[Point], target: float, maximum: bool) -> Comparison:
    kind = "maximum" if maximum else "minimum"
    paper_text = f"{kind} at Psi ~ {target:g}%"
    in_range = [p for p in points if isinstance(p.x, (int, float)) and 0.0 <= p.x <= 4.0]
    short = _too_few(name, paper_text, in_range, 3, "an optimum", " in Psi 0-4%")
    if short:
        return short
    pts = [p for p in in_range if p.estimate is not None]
    base = _at(pts, 0.0)
    if base is None:
        return _lacking(name, paper_text, in_range, (0.0,))
    pick = max if maximum else min
    best = pick(pts, key=lambda p: p.estimate.mean)
    located = best is not base and abs(best.x - target) <= paper.OPTIMUM_TOLERANCE_PERCENT
    rule = (f"reproduced when our {kind} lies within ±{paper.OPTIMUM_TOLERANCE_PERCENT:g} points of Psi = {target:g}% "
            "and stands out of the seed noise against Psi = 0; not reproduced when it stands out elsewhere, or Psi = 0 "
            "stands out against every other point")
    # the optimum must stand out of the noise against the baseline (docs/study.md asks this);
    # an optimum at Psi = 0 itself is set against the best of the others
    other = best if best is not base else pick([p for p in pts if p is not base], key=lambda p: p.estimate.mean)
    if best.estimate.half_width is None or other.estimate.half_width is None or base.estimate.half_width is None:
        return _judged(name, paper_text, INCONCLUSIVE, "one seed: no interval", pts, rule,
                       f"{kind} at Psi = {best.x:g}%", lean=located)
    gap = other.estimate.mean - base.estimate.mean
    combined = math.hypot(other.estimate.half_width, base.estimate.half_width)
    stands_out = abs(gap) > combined
    if best is base:
        verdict = NOT_REPRODUCED if stands_out else INCONCLUSIVE
        basis = (f"the {kind} is at Psi = 0: the next best (Psi = {other.x:g}%) minus Psi = 0: {gap:+.3g}, against the "
                 f"combined 95% half-widths {combined:.3g}")
    else:
        verdict = INCONCLUSIVE if not stands_out else (REPRODUCED if located else NOT_REPRODUCED)
        basis = f"{kind} (Psi = {best.x:g}%) minus Psi = 0: {gap:+.3g}, against the combined 95% half-widths {combined:.3g}"
    remark = ("the optimum stands out of the seed noise vs Psi = 0" if stands_out and best is not base else
              "the optimum is within the seed noise vs Psi = 0" if best is not base else "")
    return _judged(name, paper_text, verdict, basis, pts, rule, f"{kind} at Psi = {best.x:g}%", lean=located, remark=remark)


def _slope_row(name: str, points: list[Point], sign: int, paper_text: str,
               x_range: tuple[float, float] | None = None) -> Comparison:
    in_range = [p for p in points if isinstance(p.x, (int, float))
                and (x_range is None or x_range[0] - 1e-9 <= p.x <= x_range[1] + 1e-9)]
    short = _too_few(name, paper_text, in_range, 3, "a slope", f" in Psi {x_range[0]:g}-{x_range[1]:g}%" if x_range else "")
    if short:
        return short
    pts = [p for p in in_range if p.estimate is not None]
    xs = [p.x for p in pts for _ in p.values]
    ys = [v for p in pts for v in p.values]
    from scipy import stats as st
    fit = st.linregress(xs, ys)
    t = st.t.ppf(0.975, max(1, len(xs) - 2))
    significant = abs(fit.slope) > t * fit.stderr if fit.stderr > 0 else True
    same_sign = (fit.slope > 0) == (sign > 0)
    verdict = INCONCLUSIVE if not significant else (REPRODUCED if same_sign else NOT_REPRODUCED)
    basis = (f"least-squares slope over {len(xs)} runs: {fit.slope:.3g} per %, 95% CI "
             f"[{fit.slope - t * fit.stderr:.3g}, {fit.slope + t * fit.stderr:.3g}]")
    return _judged(name, paper_text, verdict, basis, pts,
                   "reproduced when the slope has the paper's sign beyond its 95% interval, not reproduced when it "
                   "has the other sign beyond it", f"slope {fit.slope:.3g} ± {t * fit.stderr:.2g} per % (r = {fit.rvalue:.2f})",
                   value=f"slope {fit.slope:.3g} ± {t * fit.stderr:.2g} per %", lean=same_sign)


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
    the study's points and again with the kept runs' (pipeline/paper_scale.py)."""
    name: str
    judge: Callable[..., Comparison]
    sweep: str                            # the study's sweep the points come from
    quantities: tuple                     # (metric, stage) or a Difference, one list of points each
    fallback_sweep: str | None = None     # read when `sweep` has no points (lambda: force ratios, else spreading)
    select: Callable[[Run], bool] | None = None  # the study's runs of the row (repose: one powder's)
    # which of the sweep's points `select` keeps, for the "not run" reason: a row of one powder
    # of repose_fines lacks that powder's runs, not the sweep's (the other powder's may have run)
    part: str = ""
    beside: tuple = ()                    # (label, quantity, unit scale, unit, at Psi or None): ours only, not judged
    # a headline claim: the main job (pipeline/sweeps.py, MAIN_POINTS) runs its points with seeds
    # enough for an interval (verification/pipeline/test_main_study.py checks that it does)
    headline: bool = False


def study_points(runs: list, row: Row, kept: bool = False) -> list[list[Point]]:
    """The points of each of the row's quantities: one point per swept value, its seeds pooled.
    Kept runs (`kept`) are full spreading runs: their deposition is the force-ratio sweep's, so a
    force-ratio row reads them where no force-ratio run was kept."""
    mine = [r for r in runs if row.select is None or row.select(r)]
    fallback = row.fallback_sweep or ("spreading" if kept and row.sweep == "force_ratios" else None)

    def of(sweep: str, quantity) -> list[Point]:
        if isinstance(quantity, Difference):
            return difference_points(mine, sweep, quantity.a, quantity.b)
        return sweep_points(mine, sweep, quantity)

    return [of(row.sweep, qty) or (of(fallback, qty) if fallback else []) for qty in row.quantities]


def judge_row(row: Row, runs: list, kept: bool = False, what: str = "") -> Comparison:
    """The row judged on `runs` alone: the study's, or kept runs (`what` names them, for a row
    none of them reaches: e.g. "kept paper-scale")."""
    points = study_points(runs, row, kept)
    if not any(p.runs for pts in points for p in pts):
        sweeps = row.sweep + (f" or {row.fallback_sweep}" if row.fallback_sweep else "")
        of = f"the {row.part} points of the {sweeps} sweep" if row.part else f"the {sweeps} sweep"
        return _not_run(row.name, row.judge(row.name, *points).paper,
                        f"no {what + ' ' if what else ''}run of {of}")
    c = row.judge(row.name, *points)
    if kept:
        c.support = support(c.points, kept=True)
    return c


def comparison_table(runs: list[Run], paper_scale_runs: list | None = None, yade_runs: list | None = None) -> list[Comparison]:
    """The comparison with the paper: each row judged on the study's runs and, by the same
    rule, on the kept paper-scale runs and the kept YADE runs alone (pipeline/paper_scale.py);
    the paper-scale runs also fill the rows' paper-scale column."""
    out = []
    for row in ROWS:
        c = judge_row(row, runs)
        for label, quantity, unit_scale, unit, at_x in row.beside:
            pts = sweep_points(runs, row.sweep, quantity)
            _beside(c, label, [p for p in pts if at_x is None or p.x == at_x], unit_scale, unit)
        # the paper-scale runs' values of the row's (first) metric, on every row that reads one
        plain = [qty for qty in row.quantities if not isinstance(qty, Difference)]
        if paper_scale_runs and plain:
            c.paper_scale = column(paper_scale_runs, plain[0], *PAPER_SCALE_UNITS.get(plain[0], (1.0, "")))
        c.at_paper_scale = judge_row(row, paper_scale_runs or [], kept=True, what="kept paper-scale")
        c.from_yade = judge_row(row, yade_runs or [], kept=True, what="kept YADE")
        out.append(c)
    return out


def bottom_line(c: Comparison) -> tuple[str, Comparison]:
    """The one verdict of a claim and the judgement it comes from: the first of the study's runs
    when they ran at paper scale, the kept paper-scale runs, the kept YADE runs and the study's
    runs (at its scale) that is not "not run". The paper's experiment is the paper-scale one, so a
    reduced scale's verdict counts only where no paper-scale run judges the claim."""
    order = ([("this study", c)] if c.scales == ("paper",) else []) + [
        ("kept runs", c.at_paper_scale), ("kept runs", c.from_yade), ("this study", c)]
    for source, judged in order:
        if judged is not None and judged.verdict != NOT_RUN:
            return source, judged
    return "this study", c


def _lambda_row(name: str, points: list[Point]) -> Comparison:
    p = _at(points, paper.TRANSITION_PERCENT)
    paper_text = f"lambda <~ {paper.LAMBDA_AT_TRANSITION_MAX:g} at the transition (Psi = {paper.TRANSITION_PERCENT:g}%)"
    if p is None:
        return _lacking(name, paper_text, points, (paper.TRANSITION_PERCENT,))
    bound = paper.LAMBDA_AT_TRANSITION_MAX * (1 + paper.POINT_TOLERANCE)
    e = p.estimate
    verdict = INCONCLUSIVE
    if e.half_width is not None:
        verdict = REPRODUCED if e.high <= bound else (NOT_REPRODUCED if e.low > bound else INCONCLUSIVE)
    return _judged(name, paper_text, verdict, f"{_interval(e)} against <= {bound:.3g}", [p],
                   f"reproduced when our 95% interval lies at or below {paper.LAMBDA_AT_TRANSITION_MAX:g} + "
                   f"{paper.POINT_TOLERANCE:.0%}, not reproduced when it lies wholly above", e.text(), lean=e.mean <= bound)


def _comoving_row(name: str, points: list[Point]) -> Comparison:
    paper_text = f"jump at Psi ~ {paper.TRANSITION_PERCENT:g}% (pile clumps, moves with the blade)"
    short = _too_few(name, paper_text, [p for p in points if isinstance(p.x, (int, float))], 2, "a jump")
    if short:
        return short
    pts = [p for p in points if p.estimate is not None]
    jumps = [(b.estimate.mean - a.estimate.mean, b.x, a, b) for a, b in zip(pts, pts[1:])]
    size, where, a, b = max(jumps, key=lambda j: j[0])
    located = abs(where - paper.TRANSITION_PERCENT) <= paper.OPTIMUM_TOLERANCE_PERCENT
    _, hw = welch_difference(a.estimate, b.estimate)
    # a jump counts only where it stands out of the noise of its two points
    verdict = INCONCLUSIVE if hw is None or size <= hw else (REPRODUCED if located else NOT_REPRODUCED)
    basis = ("one seed: no interval" if hw is None else
             f"largest rise {size:.3g}, 95% half-width of the difference {hw:.3g} (Welch)")
    return _judged(name, paper_text, verdict, basis, pts,
                   f"reproduced when the largest rise between neighbouring points is within ±"
                   f"{paper.OPTIMUM_TOLERANCE_PERCENT:g} points of Psi = {paper.TRANSITION_PERCENT:g}% and beyond the noise "
                   "of its two points, not reproduced when it stands out elsewhere",
                   f"largest rise {size:.3g} at Psi = {where:g}%", lean=located)


def repose_powder(run) -> str:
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
        return _lacking(name, paper.REPOSE_STATEMENT, angle_points, (0.5, 1.0), unit="z0 = {:g} nm")
    measures = (("angle atan(2H/D)", angle, "{:.3g}", True), ("retained fraction", kept, "{:.3g}", True),
                ("angle (fit, not judged)", fitted, "{:.3g}", False))
    signs, leans, parts, ours, value = [], [], [], [], []
    for label, pts, fmt, judged in measures:
        if 0.5 not in pts or 1.0 not in pts:
            continue
        a, b = pts[0.5].estimate, pts[1.0].estimate
        d, hw = welch_difference(b, a)  # value at 0.5 nm minus value at 1.0 nm
        if judged:
            signs.append(None if hw is None or abs(d) <= hw else d > 0)
            leans.append(d > 0)
            value.append(f"{label.split(' ')[-1]} {a.mean:.3g} vs {b.mean:.3g}")
        parts.append(f"{label} 0.5 - 1.0 nm: {d:+.3g}" + ("" if hw is None else f" ± {hw:.2g} (95%, Welch)"))
        ours.append(f"{label} {a.text(fmt)} vs {b.text(fmt)}")
    if signs and all(s is True for s in signs):
        verdict = REPRODUCED
    elif any(s is False for s in signs):
        verdict = NOT_REPRODUCED
    else:
        verdict = INCONCLUSIVE
    return _judged(name, paper.REPOSE_STATEMENT, verdict, "; ".join(parts), [angle[0.5], angle[1.0]],
                   "reproduced when atan(2H/D) and the retained fraction are both higher at 0.5 nm than at 1.0 nm "
                   "beyond the seed noise (Welch 95%), not reproduced when either is lower beyond it; the profile "
                   "fit's angle is not judged", "; ".join(ours),
                   value="0.5 vs 1.0 nm: " + ", ".join(value), lean=all(leans))


def _critical_radius_row(name: str, pts: list[Point]) -> Comparison:
    z0, r = paper.CRITICAL_RADIUS_EQ12
    paper_text = f"z0 <= {z0 * 1e9:g} nm for r = {r * 1e6:g} um (Eq. 12)"
    if not pts or pts[0].estimate is None:
        return _too_few(name, paper_text, pts, 1, "the escape test", noun="escape case")
    p = pts[0]
    value = p.estimate.mean
    within = abs(value - r) <= paper.POINT_TOLERANCE * r
    return _judged(name, paper_text, REPRODUCED if within else NOT_REPRODUCED,
                   f"deterministic: {value * 1e6:.4g} um against {r * 1e6:g} um ±{paper.POINT_TOLERANCE:.0%}", [p],
                   f"deterministic (one run, no random input): reproduced when within ±{paper.POINT_TOLERANCE:.0%} of "
                   "the paper's r, not reproduced otherwise; the paper's r is at z0 = 0.71 nm, ours at the swept z0",
                   f"{value * 1e6:.4g} um at z0 = {p.x:g} nm")


def _critical_radius_analytic_row(name: str, pts: list[Point]) -> Comparison:
    """Not the paper's number but its equation: the simulated escape radius against Eq. 12's
    inverse (docs/study.md asks for 2%)."""
    paper_text = "Eq. 12 (the paper's calibration), inverted at our z0"
    if not pts or pts[0].estimate is None:
        return _too_few(name, paper_text, pts, 1, "the escape test", noun="escape case")
    err = pts[0].estimate.mean
    within = abs(err) <= paper.ESCAPE_TOLERANCE
    return _judged(name, paper_text, REPRODUCED if within else NOT_REPRODUCED,
                   f"deterministic: {err:+.3%} against ±{paper.ESCAPE_TOLERANCE:.0%}", pts[:1],
                   f"deterministic: reproduced when within ±{paper.ESCAPE_TOLERANCE:.0%} of the analytic radius (the "
                   "bisection brackets the radius), not reproduced otherwise", f"{err:+.3%} from the analytic radius")


def _adhered_row(name: str, points: list[Point]) -> Comparison:
    paper_text = f"no adhering particle with d > {paper.ADHERED_MAX_DIAMETER * 1e6:g} um"
    short = _too_few(name, paper_text, points, 1, "the bound", noun="powder")
    if short:
        return short
    pts = [p for p in points if p.estimate is not None]
    worst = max(max(p.values) for p in pts)
    text = ", ".join(f"{p.x}: {p.estimate.mean * 1e6:.3g} um" for p in pts)
    bound = paper.ADHERED_MAX_DIAMETER * (1 + paper.POINT_TOLERANCE)
    # a bound on every seed: one seed beyond it refutes; all within, over >= 2 seeds a point, reproduces
    seeds = min(p.estimate.n for p in pts)
    verdict = NOT_REPRODUCED if worst > bound else (REPRODUCED if seeds >= 2 else INCONCLUSIVE)
    return _judged(name, paper_text, verdict, f"the largest over {sum(len(p.values) for p in pts)} runs: "
                   f"{worst * 1e6:.3g} um against <= {bound * 1e6:.3g} um" + (" (one seed of a powder)" if seeds < 2 else ""),
                   pts, f"reproduced when every seed (two or more a powder) adheres nothing above "
                   f"{paper.ADHERED_MAX_DIAMETER * 1e6:g} um + {paper.POINT_TOLERANCE:.0%}, not reproduced when one seed does",
                   text, lean=worst <= bound)


# The repose powders whose z0 contrast is a headline claim: the baseline (the paper's text) and
# the fines (Fig. 5's caption); pda45 costs 2.3x the fines' and runs in the paper study only
HEADLINE_REPOSE_POWDERS = ("baseline", "fines")


def _repose_rows() -> list[Row]:
    return [Row(f"repose {powder}, z0 0.5 vs 1.0 nm (Fig. 5)", _repose_row, repose_sweep(powder),
                (q.REPOSE_ANGLE_2H_D, q.REPOSE_ANGLE, q.REPOSE_RETAINED),
                select=lambda r, powder=powder: repose_powder(r) == powder,
                # the baseline is the whole repose sweep; the fines and pda45 share repose_fines
                part="" if repose_sweep(powder) == "repose" else powder,
                headline=powder in HEADLINE_REPOSE_POWDERS)
            for powder in REPOSE_POWDERS]


# The comparison table's rows, in order: each names its points and the rule that judges them.
_S, _F = "spreading", "force_ratios"
ROWS: list[Row] = [
    Row("psi (Fig. 13a)", lambda n, p: _range_row(n, p, *paper.PSI_AXIS), _S, (q.PSI,), headline=True),
    Row("psi optimum (Fig. 13a)", lambda n, p: _optimum_row(n, p, paper.PSI_OPTIMUM_PERCENT, True), _S, (q.PSI,),
        headline=True),
    Row("psi change at the optimum (Fig. 13a)",
        lambda n, p: _relative_row(n, p, paper.PSI_OPTIMUM_PERCENT, paper.PSI_GAIN_AT_OPTIMUM), _S, (q.PSI,),
        headline=True),
    Row("psi change at Psi = 3.8% (Fig. 13a)", lambda n, p: _relative_row(n, p, 3.8, paper.PSI_CHANGE_AT_3P8), _S,
        (q.PSI,), headline=True),
    Row("xi (Fig. 13b)", lambda n, p: _range_row(n, p, *paper.XI_AXIS), _S, (q.XI,),
        beside=(("coverage", q.COVERAGE, 1.0, "", None),), headline=True),
    Row("xi optimum (Fig. 13b)", lambda n, p: _optimum_row(n, p, paper.XI_OPTIMUM_PERCENT, False), _S, (q.XI,),
        headline=True),
    Row("xi change at the optimum (Fig. 13b)",
        lambda n, p: _relative_row(n, p, paper.XI_OPTIMUM_PERCENT, paper.XI_CHANGE_AT_OPTIMUM), _S, (q.XI,),
        headline=True),
    Row("alpha within zmax (Fig. 13c)", lambda n, p: _range_row(n, p, *paper.ALPHA_AXIS), _S, (q.ALPHA,),
        beside=(("overlap-only (not compared)", q.ALPHA_OVERLAP, 1.0, "", None),)),
    Row("PI literal (Fig. 15)", lambda n, p: _range_row(n, p, *paper.PI_AXIS, x_range=paper.PI_AXIS_PSI), _S, (q.PI,),
        beside=(("uniform pattern of the same N", q.PI_UNIFORM, 1.0, "", None),
                ("window-corrected (not compared)", q.PI_CORRECTED, 1.0, "", None))),
    Row("PI trend (Fig. 15)", lambda n, p: _slope_row(n, p, +1, "rises almost linearly", paper.PI_AXIS_PSI), _S, (q.PI,)),
    Row("PI trend beyond a uniform pattern of the same N (Fig. 15)",
        lambda n, p: _slope_row(n, p, +1, "the rise is clustering, not the number of fines", paper.PI_AXIS_PSI),
        _S, (Difference(q.PI, q.PI_UNIFORM),)),
    Row("gamma_f (Fig. 16a)", lambda n, p: _range_row(n, p, *paper.GAMMA_F_AXIS), _F, (q.GAMMA_F,),
        headline=True),
    Row("gamma_f at the transition (Fig. 16a)",
        lambda n, p: _point_row(n, p, *paper.GAMMA_F_AT_TRANSITION, 1.0, ""), _F, (q.GAMMA_F,), headline=True),
    Row("gamma_f trend (Fig. 16a)", lambda n, p: _slope_row(n, p, +1, "linear, rising"), _F, (q.GAMMA_F,),
        headline=True),
    Row("gamma_e (Fig. 16b)", lambda n, p: _range_row(n, p, *paper.GAMMA_E_AXIS), _F, (q.GAMMA_E,),
        headline=True),
    Row("gamma_e at the transition (Fig. 16b)",
        lambda n, p: _point_row(n, p, *paper.GAMMA_E_AT_TRANSITION, 1.0, ""), _F, (q.GAMMA_E,), headline=True),
    Row("gamma_e trend (Fig. 16b)", lambda n, p: _slope_row(n, p, +1, "linear, rising"), _F, (q.GAMMA_E,),
        headline=True),
    Row("Rbar_eq at Psi = 0 (Fig. 18b)", lambda n, p: _point_row(n, p, *paper.RBAR_EQ_LINE[0], 1e6, "um"), _S, (q.RBAR_EQ,),
        beside=(("pairs and bed (not compared)", q.RBAR_EQ_WITH_BED, 1e6, "um", 0.0),), headline=True),
    Row("Rbar_eq at Psi = 4% (Fig. 18b)", lambda n, p: _point_row(n, p, *paper.RBAR_EQ_LINE[1], 1e6, "um"), _S,
        (q.RBAR_EQ,), headline=True),
    Row("Rbar_eq trend (Fig. 18b)", lambda n, p: _slope_row(n, p, -1, "falls linearly"), _S, (q.RBAR_EQ,),
        headline=True),
    Row("lambda at the transition (Fig. 14e)", _lambda_row, _F, (q.LAMBDA,), fallback_sweep=_S),
    Row("co-moving fraction (transition)", _comoving_row, _S, (q.COMOVING,)),
    *_repose_rows(),
    Row("critical radius, escape test (Eq. 12)", _critical_radius_row, "escape", (q.CRITICAL_RADIUS,)),
    Row("escape radius vs Eq. 12", _critical_radius_analytic_row, "escape", (q.CRITICAL_RADIUS_ERROR,)),
    Row("largest adhering diameter (Fig. 8)", _adhered_row, "tapoff", (q.ADHERED_MAX_DIAMETER,)),
]
