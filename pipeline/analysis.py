"""From database runs to sweep points: each point's seeds pooled into a mean and a 95% CI, and
the comparison against the paper's values (paper_values.py)."""
from __future__ import annotations

import math
from dataclasses import dataclass

from . import paper_values as paper
from . import quantities as q
from .db import Run
from .solvers import same_code_version
from .stats import Estimate, estimate


def sweep_x(run: Run):
    """The swept parameter of a run: Psi in percent, z0 in nm, or the tap-off powder's name."""
    if run.sweep in ("spreading", "force_ratios"):
        return round(100.0 * (run.fine_fraction if run.fine_fraction is not None
                              else run.canonical.get("fine_fraction", 0.0)), 6)
    if run.sweep in ("repose", "escape"):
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


def sweep_points(runs: list[Run], sweep: str, quantity: tuple[str, str], scale: float = 1.0) -> list[Point]:
    """One point per swept value, ordered by it: the seed values of `quantity`, scaled."""
    groups: dict = {}
    for r in runs:
        if r.sweep == sweep and r.status == "completed":
            groups.setdefault(sweep_x(r), []).append(r)
    out = []
    for x in sorted(groups, key=lambda v: (isinstance(v, str), v)):
        values = [r.value(*quantity) for r in groups[x]]
        values = [v * scale for v in values if v is not None]
        out.append(Point(x, estimate(values), values, groups[x]))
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
@dataclass
class Comparison:
    quantity: str
    ours: str
    paper: str
    agree: bool | None        # None: no data, or not decidable
    within_noise: bool | None  # the paper's value lies inside our 95% CI (None: no point value or n < 2)
    note: str = ""


def _at(points: list[Point], x: float) -> Point | None:
    for p in points:
        if p.estimate is not None and isinstance(p.x, (int, float)) and abs(p.x - x) < 1e-6:
            return p
    return None


def _fmt(v: float, digits: int = 4) -> str:
    return f"{v:.{digits}g}"


def _in_ci(e: Estimate, value: float) -> bool | None:
    return None if e.half_width is None else abs(e.mean - value) <= e.half_width


def _point_row(name: str, points: list[Point], x: float, value: float, unit_scale: float, unit: str) -> Comparison:
    p = _at(points, x)
    paper_text = f"{_fmt(value * unit_scale)} {unit}".rstrip() + f" at Psi = {x:g}%"
    if p is None:
        return Comparison(name, "no data", paper_text, None, None)
    e = p.estimate
    agree = abs(e.mean - value) <= paper.POINT_TOLERANCE * abs(value)
    ours = Estimate(e.mean * unit_scale, None if e.half_width is None else e.half_width * unit_scale, e.n, None)
    return Comparison(name, (ours.text() + f" {unit}").rstrip(), paper_text, agree, _in_ci(e, value),
                      f"agree = within {paper.POINT_TOLERANCE:.0%} of the paper's value")


def _range_row(name: str, points: list[Point], lo: float, hi: float, unit_scale: float = 1.0, unit: str = "",
               x_range: tuple[float, float] | None = None) -> Comparison:
    pts = [p for p in points if p.estimate is not None
           and (x_range is None or x_range[0] - 1e-9 <= p.x <= x_range[1] + 1e-9)]
    paper_text = f"axis {_fmt(lo * unit_scale)}-{_fmt(hi * unit_scale)} {unit}".rstrip()
    if x_range:
        paper_text += f" for Psi {x_range[0]:g}-{x_range[1]:g}%"
    if not pts:
        return Comparison(name, "no data", paper_text, None, None)
    means = [p.estimate.mean for p in pts]
    inside = sum(lo <= m <= hi for m in means)
    ours = f"{_fmt(min(means) * unit_scale)} to {_fmt(max(means) * unit_scale)} {unit}".rstrip()
    return Comparison(name, ours + f" ({inside}/{len(means)} points inside)", paper_text, inside == len(means), None,
                      "weak check: the paper's plot axis")


def _relative_row(name: str, points: list[Point], x: float, change: float) -> Comparison:
    base, at = _at(points, 0.0), _at(points, x)
    paper_text = f"{change:+.2%} vs Psi = 0 at Psi = {x:g}%"
    if base is None or at is None:
        return Comparison(name, "no data", paper_text, None, None)
    rel = at.estimate.mean / base.estimate.mean - 1.0
    # noise of the ratio from the two CIs (first order)
    noise = None
    if base.estimate.half_width is not None and at.estimate.half_width is not None:
        noise = math.hypot(at.estimate.half_width / at.estimate.mean, base.estimate.half_width / base.estimate.mean) * (1 + rel)
    agree = (rel > 0) == (change > 0)
    ours = f"{rel:+.2%}" + (f" ± {noise:.2%}" if noise is not None else "")
    return Comparison(name, ours, paper_text, agree, None if noise is None else abs(rel - change) <= noise,
                      "agree = same sign")


def _optimum_row(name: str, points: list[Point], target: float, maximum: bool) -> Comparison:
    pts = [p for p in points if p.estimate is not None and 0.0 <= p.x <= 4.0]
    paper_text = f"{'maximum' if maximum else 'minimum'} at Psi ~ {target:g}%"
    if len(pts) < 3:
        return Comparison(name, "no data", paper_text, None, None)
    best = (max if maximum else min)(pts, key=lambda p: p.estimate.mean)
    # does the optimum stand out of the noise against the baseline (docs/study.md asks this)?
    base = _at(pts, 0.0)
    stands_out = None
    if base is not None and best is not base and best.estimate.half_width is not None and base.estimate.half_width is not None:
        gap = best.estimate.mean - base.estimate.mean
        stands_out = abs(gap) > math.hypot(best.estimate.half_width, base.estimate.half_width)
    note = {None: "", True: "optimum stands out of the seed noise vs Psi = 0",
            False: "optimum is within the seed noise vs Psi = 0"}[stands_out]
    return Comparison(name, f"{'maximum' if maximum else 'minimum'} at Psi = {best.x:g}%", paper_text,
                      abs(best.x - target) <= paper.OPTIMUM_TOLERANCE_PERCENT, None, note)


def _slope_row(name: str, points: list[Point], sign: int, paper_text: str,
               x_range: tuple[float, float] | None = None) -> Comparison:
    pts = [p for p in points if p.estimate is not None and isinstance(p.x, (int, float))
           and (x_range is None or x_range[0] - 1e-9 <= p.x <= x_range[1] + 1e-9)]
    if len(pts) < 3:
        return Comparison(name, "no data", paper_text, None, None)
    xs = [p.x for p in pts for _ in p.values]
    ys = [v for p in pts for v in p.values]
    from scipy import stats as st
    fit = st.linregress(xs, ys)
    t = st.t.ppf(0.975, max(1, len(xs) - 2))
    significant = abs(fit.slope) > t * fit.stderr if fit.stderr > 0 else True
    agree = (fit.slope > 0) == (sign > 0) and significant
    return Comparison(name, f"slope {fit.slope:.3g} ± {t * fit.stderr:.2g} per % (r = {fit.rvalue:.2f})", paper_text,
                      agree, None, "agree = slope of the paper's sign, beyond its 95% CI")


def comparison_table(runs: list[Run]) -> list[Comparison]:
    spread = {k: sweep_points(runs, "spreading", v) for k, v in
              {"psi": q.PSI, "xi": q.XI, "alpha": q.ALPHA, "pi": q.PI, "rbar": q.RBAR_EQ,
               "comoving": q.COMOVING, "lambda": q.LAMBDA}.items()}
    force = {k: sweep_points(runs, "force_ratios", v) for k, v in
             {"gf": q.GAMMA_F, "ge": q.GAMMA_E, "lambda": q.LAMBDA}.items()}
    rows = [
        _range_row("psi (Fig. 13a)", spread["psi"], *paper.PSI_AXIS),
        _optimum_row("psi optimum (Fig. 13a)", spread["psi"], paper.PSI_OPTIMUM_PERCENT, True),
        _relative_row("psi change at the optimum (Fig. 13a)", spread["psi"], paper.PSI_OPTIMUM_PERCENT, paper.PSI_GAIN_AT_OPTIMUM),
        _relative_row("psi change at Psi = 3.8% (Fig. 13a)", spread["psi"], 3.8, paper.PSI_CHANGE_AT_3P8),
        _range_row("xi (Fig. 13b)", spread["xi"], *paper.XI_AXIS),
        _optimum_row("xi optimum (Fig. 13b)", spread["xi"], paper.XI_OPTIMUM_PERCENT, False),
        _relative_row("xi change at the optimum (Fig. 13b)", spread["xi"], paper.XI_OPTIMUM_PERCENT, paper.XI_CHANGE_AT_OPTIMUM),
        _range_row("alpha (Fig. 13c)", spread["alpha"], *paper.ALPHA_AXIS),
        _range_row("PI (Fig. 15)", spread["pi"], *paper.PI_AXIS, x_range=paper.PI_AXIS_PSI),
        _slope_row("PI trend (Fig. 15)", spread["pi"], +1, "rises almost linearly", paper.PI_AXIS_PSI),
        _range_row("gamma_f (Fig. 16a)", force["gf"], *paper.GAMMA_F_AXIS),
        _point_row("gamma_f at the transition (Fig. 16a)", force["gf"], *paper.GAMMA_F_AT_TRANSITION, 1.0, ""),
        _slope_row("gamma_f trend (Fig. 16a)", force["gf"], +1, "linear, rising"),
        _range_row("gamma_e (Fig. 16b)", force["ge"], *paper.GAMMA_E_AXIS),
        _point_row("gamma_e at the transition (Fig. 16b)", force["ge"], *paper.GAMMA_E_AT_TRANSITION, 1.0, ""),
        _slope_row("gamma_e trend (Fig. 16b)", force["ge"], +1, "linear, rising"),
        _point_row("Rbar_eq at Psi = 0 (Fig. 18b)", spread["rbar"], *paper.RBAR_EQ_LINE[0], 1e6, "um"),
        _point_row("Rbar_eq at Psi = 4% (Fig. 18b)", spread["rbar"], *paper.RBAR_EQ_LINE[1], 1e6, "um"),
        _slope_row("Rbar_eq trend (Fig. 18b)", spread["rbar"], -1, "falls linearly"),
        _lambda_row(force["lambda"] or spread["lambda"]),
        _comoving_row(spread["comoving"]),
        _repose_row(runs),
        _critical_radius_row(runs),
        _critical_radius_analytic_row(runs),
        _adhered_row(runs),
    ]
    return rows


def _lambda_row(points: list[Point]) -> Comparison:
    p = _at(points, paper.TRANSITION_PERCENT)
    paper_text = f"lambda <~ {paper.LAMBDA_AT_TRANSITION_MAX:g} at the transition (Psi = {paper.TRANSITION_PERCENT:g}%)"
    if p is None:
        return Comparison("lambda at the transition (Fig. 14e)", "no data", paper_text, None, None)
    return Comparison("lambda at the transition (Fig. 14e)", p.estimate.text(), paper_text,
                      p.estimate.mean <= paper.LAMBDA_AT_TRANSITION_MAX * (1 + paper.POINT_TOLERANCE), None,
                      f"agree = at most {paper.LAMBDA_AT_TRANSITION_MAX:g} + {paper.POINT_TOLERANCE:.0%}")


def _comoving_row(points: list[Point]) -> Comparison:
    paper_text = f"jump at Psi ~ {paper.TRANSITION_PERCENT:g}% (pile clumps, moves with the blade)"
    pts = [p for p in points if p.estimate is not None]
    if len(pts) < 2:
        return Comparison("co-moving fraction (transition)", "no data", paper_text, None, None)
    jumps = [(b.estimate.mean - a.estimate.mean, b.x) for a, b in zip(pts, pts[1:])]
    size, where = max(jumps)
    return Comparison("co-moving fraction (transition)", f"largest rise {size:.3g} at Psi = {where:g}%", paper_text,
                      abs(where - paper.TRANSITION_PERCENT) <= paper.OPTIMUM_TOLERANCE_PERCENT, None,
                      "agree = the largest rise between neighbouring points is at the transition")


def _repose_row(runs: list[Run]) -> Comparison:
    pts = {p.x: p for p in sweep_points(runs, "repose", q.REPOSE_ANGLE) if p.estimate is not None}
    paper_text = paper.REPOSE_STATEMENT
    if 0.5 not in pts or 1.0 not in pts:
        return Comparison("repose angle, z0 0.5 vs 1.0 nm (Fig. 5)", "no data", paper_text, None, None)
    a, b = pts[0.5].estimate, pts[1.0].estimate
    from .stats import difference
    d, hw = difference(b, a)
    significance = "" if hw is None else ("; the difference stands out of the seed noise (95%)" if abs(d) > hw
                                          else "; the difference is within the seed noise (95%)")
    return Comparison("repose angle, z0 0.5 vs 1.0 nm (Fig. 5)", f"{a.mean:.3g} vs {b.mean:.3g} deg", paper_text,
                      d > 0, None, "agree = steeper heap at 0.5 nm" + significance)


def _critical_radius_row(runs: list[Run]) -> Comparison:
    pts = sweep_points(runs, "escape", q.CRITICAL_RADIUS)
    z0, r = paper.CRITICAL_RADIUS_EQ12
    paper_text = f"z0 <= {z0 * 1e9:g} nm for r = {r * 1e6:g} um (Eq. 12)"
    if not pts or pts[0].estimate is None:
        return Comparison("critical radius, escape test (Eq. 12)", "no data", paper_text, None, None)
    p = pts[0]
    value = p.estimate.mean
    return Comparison("critical radius, escape test (Eq. 12)", f"{value * 1e6:.4g} um at z0 = {p.x:g} nm", paper_text,
                      abs(value - r) <= paper.POINT_TOLERANCE * r, None,
                      "deterministic (one run); the paper's r is at z0 = 0.71 nm, ours at the swept z0")


def _critical_radius_analytic_row(runs: list[Run]) -> Comparison:
    """Not the paper's number but its equation: the simulated escape radius against Eq. 12's
    inverse (docs/study.md asks for 2%)."""
    pts = sweep_points(runs, "escape", q.CRITICAL_RADIUS_ERROR)
    paper_text = f"Eq. 12 (the paper's calibration), inverted at our z0"
    if not pts or pts[0].estimate is None:
        return Comparison("escape radius vs Eq. 12", "no data", paper_text, None, None)
    err = pts[0].estimate.mean
    return Comparison("escape radius vs Eq. 12", f"{err:+.3%} from the analytic radius", paper_text,
                      abs(err) <= paper.ESCAPE_TOLERANCE, None,
                      f"agree = within {paper.ESCAPE_TOLERANCE:.0%} (the bisection brackets the radius)")


def _adhered_row(runs: list[Run]) -> Comparison:
    pts = [p for p in sweep_points(runs, "tapoff", q.ADHERED_MAX_DIAMETER) if p.estimate is not None]
    paper_text = f"no adhering particle with d > {paper.ADHERED_MAX_DIAMETER * 1e6:g} um"
    if not pts:
        return Comparison("largest adhering diameter (Fig. 8)", "no data", paper_text, None, None)
    worst = max(max(p.values) for p in pts)
    text = ", ".join(f"{p.x}: {p.estimate.mean * 1e6:.3g} um" for p in pts)
    return Comparison("largest adhering diameter (Fig. 8)", text, paper_text,
                      worst <= paper.ADHERED_MAX_DIAMETER * (1 + paper.POINT_TOLERANCE), None,
                      f"agree = every seed at most {paper.ADHERED_MAX_DIAMETER * 1e6:g} um + {paper.POINT_TOLERANCE:.0%}")
