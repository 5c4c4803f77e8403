"""The kept runs the comparison and the figures set beside the study's: the paper-scale
reference runs of data/reference/paper_scale/<run>/ and the YADE runs of
data/reference/crosscode/<run>/ (case.json, run.json, metrics.json; data/reference/paper_scale/
README.md says how to add one), read by pipeline/kept_runs.py as the database's runs, so the row's
rule judges them as it judges the study's runs (pipeline/analysis.py)."""
from pathlib import Path

from . import kept_runs
from .points import PSI_SWEEPS, difference_points, sweep_points

REFERENCE_DIR = kept_runs.REFERENCE_ROOT / "paper_scale"
CROSSCODE_DIR = kept_runs.REFERENCE_ROOT / "crosscode"


def load(directory: Path = REFERENCE_DIR, solver: str | None = None) -> list:
    """Every completed kept run under `directory` (none if it does not exist), in name order;
    only the runs of `solver` (run.json's "solver") if given."""
    return [r for r in kept_runs.load(Path(directory)) if solver is None or r.solver == solver]


def load_yade(directory: Path = CROSSCODE_DIR) -> list:
    """The YADE runs kept under data/reference/crosscode/ (none while the folder does not exist)."""
    return load(directory, solver="yade")


def points(runs: list, quantity: tuple, minus: tuple | None = None) -> list:
    """The kept spreading runs as sweep points of one metric@stage (less `minus`, measured on
    the same run, if given), like the study's (pipeline/points.py, sweep_points): one per Psi
    that has values, in Psi order, with the seeds' mean and 95% t-interval (pipeline/stats.py)
    and the runs it pools."""
    pts = (difference_points(runs, PSI_SWEEPS, quantity, minus) if minus is not None
           else sweep_points(runs, PSI_SWEEPS, quantity))
    return [p for p in pts if p.estimate is not None]


def column(runs: list, quantity: tuple, unit_scale: float = 1.0, unit: str = "") -> str:
    """The kept runs' values of one metric@stage grouped by Psi: the seeds' mean ± 95% t-interval
    (one seed: its value) and the seeds, in name order, e.g. "Psi 0%: 0.4789 ± 0.018 (seeds 1, 2);
    Psi 1.5%: 0.4887 (seed 1)"; "" when none has it. (docs/study.md lists each seed's value.)"""
    parts = []
    for point in points(runs, quantity):
        e = point.estimate
        value = f"{e.mean * unit_scale:.4g}" + (f" ± {e.half_width * unit_scale:.2g}" if e.half_width is not None else "")
        seeds = ", ".join(str(r.seed) for r in point.runs)
        parts.append(f"Psi {point.x:g}%: {value}{(' ' + unit) if unit else ''} "
                     f"({'seeds' if len(point.runs) > 1 else 'seed'} {seeds})")
    return "; ".join(parts)
