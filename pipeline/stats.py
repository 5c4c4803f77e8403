"""Seed statistics: the mean of a point's seeds with a 95% confidence interval from the
t-distribution (the paper ran one realisation per point; we run several, docs/study.md)."""
from __future__ import annotations

import math
from dataclasses import dataclass

from scipy import stats as _st


@dataclass(frozen=True)
class Estimate:
    mean: float
    half_width: float | None  # 95% CI half-width; None with fewer than 2 values
    n: int
    std: float | None

    @property
    def low(self):
        return None if self.half_width is None else self.mean - self.half_width

    @property
    def high(self):
        return None if self.half_width is None else self.mean + self.half_width

    def text(self, fmt: str = "{:.4g}") -> str:
        if self.half_width is None:
            return fmt.format(self.mean) + " (n=1)"
        return f"{fmt.format(self.mean)} ± {fmt.format(self.half_width)} (n={self.n})"


def estimate(values) -> Estimate | None:
    """Mean and 95% t-interval of the finite values; None when there are none."""
    xs = [float(v) for v in values if v is not None and math.isfinite(float(v))]
    if not xs:
        return None
    n = len(xs)
    mean = sum(xs) / n
    if n < 2:
        return Estimate(mean, None, 1, None)
    std = math.sqrt(sum((x - mean) ** 2 for x in xs) / (n - 1))
    return Estimate(mean, float(_st.t.ppf(0.975, n - 1)) * std / math.sqrt(n), n, std)


def difference(a: Estimate, b: Estimate) -> tuple[float, float | None]:
    """b - a and the 95% half-width of that difference (Welch), None when either has n < 2."""
    d = b.mean - a.mean
    if a.std is None or b.std is None:
        return d, None
    va, vb = a.std ** 2 / a.n, b.std ** 2 / b.n
    if va + vb == 0.0:
        return d, 0.0
    dof = (va + vb) ** 2 / ((va ** 2 / (a.n - 1) if a.n > 1 else 0) + (vb ** 2 / (b.n - 1) if b.n > 1 else 0))
    return d, float(_st.t.ppf(0.975, dof)) * math.sqrt(va + vb)
