#!/usr/bin/python3
"""Writes baseline.csv: the baseline powder of docs/study.md as a sieve table. A volume-based
log-normal with sigma_ln 0.30 truncated to [45, 150] um, its median set so that the truncated
powder's mass median is d50 = 89 um (the paper's value; the untruncated median is then 90.2 um),
as mass % per 5 um bin. `--sigma S --out FILE` writes the same construction with another width
(the sensitivity of docs/study.md)."""
import argparse
from math import erf, exp, log, sqrt

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--sigma", type=float, default=0.30, help="sigma_ln of the volume log-normal (0.30)")
parser.add_argument("--out", default="baseline.csv", help="output table (baseline.csv)")
args = parser.parse_args()
SIGMA, D50, LO, HI = args.sigma, 89.0, 45.0, 150.0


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
with open(args.out, "w") as f:
    f.write(f"# Baseline powder (docs/study.md): volume-based log-normal, sigma_ln {SIGMA:.2f}, truncated to [45, 150] um, untruncated\n")
    f.write(f"# median {exp(mu):.3f} um so that the truncated mass median d50 = 89 um. Mass % per 5 um bin (data/psd/make_baseline.py).\n")
    f.write("d_min_um,d_max_um,mass_percent\n")
    for lo, hi in zip(edges[:-1], edges[1:]):
        f.write(f"{lo},{hi},{100 * (cdf(hi, mu) - cdf(lo, mu)) / total:.6f}\n")
