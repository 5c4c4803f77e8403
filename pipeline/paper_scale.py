"""The paper-scale reference runs kept in data/reference/paper_scale/<run>/ (case.json, run.json,
metrics.json of `fineflow run` and `fineflow metrics`; the folder's README.md says how to add
one): their metrics by Psi and seed, for the report's column beside the paper's values and our
intervals, and as sweep points (mean and 95% t-interval over the seeds of each Psi, as the
study's) for the rows' verdict at paper scale. Read only here."""
import json
import math
from dataclasses import dataclass
from pathlib import Path

REFERENCE_DIR = Path(__file__).resolve().parent.parent / "data" / "reference" / "paper_scale"


@dataclass
class PaperScaleRun:
    name: str
    fine_fraction_percent: float
    seed: int | None
    code_version: str
    metrics: dict  # (name, stage) -> value


def _read(path: Path) -> dict:
    try:
        with open(path) as f:
            return json.load(f)
    except OSError as e:
        raise ValueError(f"{path}: cannot read the paper-scale reference run: {e.strerror}") from None
    except ValueError as e:
        raise ValueError(f"{path}: not valid JSON ({e})") from None


def load(directory: Path = REFERENCE_DIR) -> list[PaperScaleRun]:
    """Every run folder under `directory` (none if it does not exist), in name order."""
    runs = []
    for folder in sorted(p for p in Path(directory).glob("*") if p.is_dir()):
        case, run, metrics = (_read(folder / f) for f in ("case.json", "run.json", "metrics.json"))
        try:
            values = {(m["name"], m["stage"]): m["value"] for m in metrics["metrics"]}
        except (KeyError, TypeError):
            raise ValueError(f"{folder / 'metrics.json'}: $.metrics must list objects with name, stage and value") from None
        runs.append(PaperScaleRun(folder.name, round(100.0 * float(case.get("fine_fraction", 0.0)), 6),
                                  run.get("seed"), str(run.get("code_version", "")), values))
    return runs


def _by_psi(runs: list[PaperScaleRun], quantity: tuple, minus: tuple | None = None) -> dict[float, list[tuple]]:
    """The runs' finite values of one metric@stage (less `minus`, measured on the same run, if
    given) grouped by Psi, in Psi order, each group as (run, value) in the runs' order."""
    groups: dict[float, list[tuple]] = {}
    for r in runs:
        value = r.metrics.get(quantity)
        if minus is not None and value is not None:
            other = r.metrics.get(minus)
            value = None if other is None else value - other
        if isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value):
            groups.setdefault(r.fine_fraction_percent, []).append((r, float(value)))
    return dict(sorted(groups.items()))


def column(runs: list[PaperScaleRun], quantity: tuple, unit_scale: float = 1.0, unit: str = "") -> str:
    """The reference values of one metric@stage grouped by Psi: the seeds' mean ± 95% t-interval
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


def points(runs: list[PaperScaleRun], quantity: tuple, minus: tuple | None = None) -> list:
    """The runs as sweep points of one metric@stage (less `minus`, measured on the same run, if
    given), like the study's (pipeline/analysis.py, sweep_points): one per Psi that has values,
    in Psi order, with the seeds' mean and 95% t-interval (pipeline/stats.py) and the runs it
    pools."""
    from .analysis import Point
    from .stats import estimate
    return [Point(psi, estimate([v for _, v in group]), [v for _, v in group], [r for r, _ in group])
            for psi, group in _by_psi(runs, quantity, minus).items()]
