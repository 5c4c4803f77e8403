"""Grouping runs into points: the cases that differ only in their seed, and a sweep's points
(one per swept value, its seeds pooled) that the comparison (analysis.py), the kept runs'
column (paper_scale.py) and the figures read."""
from __future__ import annotations

import json
from dataclasses import dataclass

from .db import Run
from .stats import Estimate, estimate

PSI_SWEEPS = ("spreading", "force_ratios")  # a kept spreading run's deposition is the force-ratio sweep's


def point_key(run: Run) -> str:
    """The canonical case without its seed and name: one key per sweep point."""
    canon = {k: v for k, v in run.canonical.items() if k not in ("seed",)}
    return json.dumps(canon, sort_keys=True)


def point_label(run: Run) -> str:
    name = run.case_name or run.case_type
    return f"{name} ({run.scale})" if run.scale else name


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


def _completed_by_value(runs: list[Run], sweep) -> list[tuple]:
    """The sweep's (or sweeps', a tuple) completed runs grouped by swept value, in the value's order."""
    sweeps = (sweep,) if isinstance(sweep, str) else tuple(sweep)
    groups: dict = {}
    for r in runs:
        if r.sweep in sweeps and r.status == "completed":
            groups.setdefault(sweep_x(r), []).append(r)
    return [(x, groups[x]) for x in sorted(groups, key=lambda v: (isinstance(v, str), v))]


def sweep_points(runs: list[Run], sweep, quantity: tuple[str, str], scale: float = 1.0) -> list[Point]:
    """One point per swept value, ordered by it: the seed values of `quantity`, scaled."""
    out = []
    for x, group in _completed_by_value(runs, sweep):
        values = [r.value(*quantity) for r in group]
        values = [v * scale for v in values if v is not None]
        out.append(Point(x, estimate(values), values, group))
    return out


def difference_points(runs: list[Run], sweep, a: tuple[str, str], b: tuple[str, str]) -> list[Point]:
    """Like sweep_points for the per-run difference a - b (both measured on the same run)."""
    out = []
    for x, group in _completed_by_value(runs, sweep):
        values = [r.value(*a) - r.value(*b) for r in group if r.value(*a) is not None and r.value(*b) is not None]
        out.append(Point(x, estimate(values), values, group))
    return out
