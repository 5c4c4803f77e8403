#!/usr/bin/python3
"""Writes baseline.csv: the baseline powder of docs/study.md as a sieve table. A volume-based
log-normal with sigma_ln 0.30 truncated to [45, 150] um, its median set so that the truncated
powder's mass median is d50 = 89 um (the paper's value; the untruncated median is then 90.2 um),
as mass % per 5 um bin."""
from math import erf, exp, log, sqrt

SIGMA, D50, LO, HI = 0.30, 89.0, 45.0, 150.0


def cdf(d, mu):
    return 0.5 * (1 + erf((log(d) - mu) / (SIGMA * sqrt(2))))


def truncated_median_error(mu):
    return (cdf(D50, mu) - cdf(LO, mu)) / (cdf(HI, mu) - cdf(LO, mu)) - 0.5


a, b = log(70.0), log(110.0)
for _ in range(100):
    m = 0.5 * (a + b)
    a, b = (m, b) if truncated_median_error(m) > 0 else (a, m)
mu = 0.5 * (a + b)
edges = list(range(45, 151, 5))
total = cdf(HI, mu) - cdf(LO, mu)
with open("baseline.csv", "w") as f:
    f.write(f"# Baseline powder (docs/study.md): volume-based log-normal, sigma_ln 0.30, truncated to [45, 150] um, untruncated\n")
    f.write(f"# median {exp(mu):.3f} um so that the truncated mass median d50 = 89 um. Mass % per 5 um bin (data/psd/make_baseline.py).\n")
    f.write("d_min_um,d_max_um,mass_percent\n")
    for lo, hi in zip(edges[:-1], edges[1:]):
        f.write(f"{lo},{hi},{100 * (cdf(hi, mu) - cdf(lo, mu)) / total:.6f}\n")
