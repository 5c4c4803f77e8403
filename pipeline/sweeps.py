"""The paper study's sweeps (docs/study.md, "Sweeps") expanded into case-file documents.

Only the parameters a sweep varies are written; everything else is the case type's default
(docs/case_files.md), so the canonical form and the case id come from the solver, never from
here (`fineflow case FILE`)."""
from __future__ import annotations

from dataclasses import dataclass, field

SCALES = ("smoke", "quick", "paper")

# docs/study.md "Sweeps", Psi in percent
SPREADING_PSI = (0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 3.8, 4.0)
FORCE_RATIO_PSI = tuple(float(p) for p in range(0, 21, 2))
REPOSE_Z0_NM = (0.5, 0.7, 1.0)
TAPOFF_POWDERS = ("pda", "pdb", "pdc")
TAPOFF_Z0_NM = 0.7

SWEEPS = ("spreading", "force_ratios", "repose", "escape", "tapoff")


@dataclass(frozen=True)
class CaseSpec:
    """One case of a sweep: its file name (unique in a study), the sweep it belongs to, the
    value of the swept parameter, the seed, and the case-file document."""

    label: str
    sweep: str
    parameter: str
    value: float | str
    seed: int
    document: dict = field(compare=False)


def _psi_label(psi_percent: float) -> str:
    return f"{psi_percent:g}".replace(".", "p")


def _z0_material(z0_nm: float) -> dict:
    return {"steel": {"z0": f"{z0_nm:g} nm"}}


def spreading_cases(scale: str, seeds: int, stop_after_deposition: bool) -> list[CaseSpec]:
    sweep = "force_ratios" if stop_after_deposition else "spreading"
    values = FORCE_RATIO_PSI if stop_after_deposition else SPREADING_PSI
    out = []
    for psi in values:
        for seed in range(1, seeds + 1):
            doc = {
                "case_type": "spreading",
                "name": f"{sweep} Psi={psi:g}%",
                "scale": scale,
                "seed": seed,
                # the percent value divided by 100 then rounded, so 3.8% is 0.038, not 0.0379999...
                "fine_fraction": round(psi / 100.0, 12),
            }
            if stop_after_deposition:
                doc["spreading"] = {"stop_after_deposition": True}
            out.append(CaseSpec(f"{sweep}-psi{_psi_label(psi)}-{scale}-s{seed}", sweep, "fine_fraction_percent",
                                psi, seed, doc))
    return out


def repose_cases(scale: str, seeds: int) -> list[CaseSpec]:
    out = []
    for z0 in REPOSE_Z0_NM:
        for seed in range(1, seeds + 1):
            doc = {"case_type": "repose", "name": f"repose z0={z0:g} nm", "scale": scale, "seed": seed,
                   "materials": _z0_material(z0)}
            out.append(CaseSpec(f"repose-z0-{_psi_label(z0)}nm-{scale}-s{seed}", "repose", "z0_nm", z0, seed, doc))
    return out


def escape_cases(scale: str) -> list[CaseSpec]:
    # The escape test has no random input (one particle per radius, launched deterministically),
    # so one seed says all; more seeds would repeat it.
    doc = {"case_type": "adhesion", "name": "escape test", "mode": "escape", "scale": scale, "seed": 1,
           "materials": _z0_material(TAPOFF_Z0_NM)}
    return [CaseSpec(f"escape-{scale}", "escape", "z0_nm", TAPOFF_Z0_NM, 1, doc)]


def tapoff_cases(scale: str, seeds: int) -> list[CaseSpec]:
    out = []
    for powder in TAPOFF_POWDERS:
        for seed in range(1, seeds + 1):
            doc = {"case_type": "adhesion", "name": f"tap-off {powder}", "mode": "tapoff", "scale": scale,
                   "seed": seed, "materials": _z0_material(TAPOFF_Z0_NM),
                   "powders": {"coarse": {"psd": powder}}}
            out.append(CaseSpec(f"tapoff-{powder}-{scale}-s{seed}", "tapoff", "powder", powder, seed, doc))
    return out


def _chosen_sweeps(scale: str, seeds: int, only: list[str] | None, sweeps) -> list[str]:
    """A study's arguments checked: the sweeps --only picks (all when none), naming what is allowed."""
    if scale not in SCALES:
        raise ValueError(f"--scale: is {scale!r}, allowed {', '.join(SCALES)}")
    if seeds < 1:
        raise ValueError(f"--seeds: is {seeds}, allowed >= 1")
    chosen = list(only) if only else list(sweeps)
    for name in chosen:
        if name not in sweeps:
            raise ValueError(f"--only: is {name!r}, allowed {', '.join(sweeps)}")
    return chosen


def paper_study(scale: str = "quick", seeds: int = 3, only: list[str] | None = None) -> list[CaseSpec]:
    """Every case of the paper study at one scale, seeds 1..seeds per point, in a stable order."""
    chosen = _chosen_sweeps(scale, seeds, only, SWEEPS)
    cases: list[CaseSpec] = []
    for name in SWEEPS:  # the study's order, whatever order --only lists them in
        if name not in chosen:
            continue
        if name == "spreading":
            cases += spreading_cases(scale, seeds, False)
        elif name == "force_ratios":
            cases += spreading_cases(scale, seeds, True)
        elif name == "repose":
            cases += repose_cases(scale, seeds)
        elif name == "escape":
            cases += escape_cases(scale)
        else:
            cases += tapoff_cases(scale, seeds)
    return cases


# The cross-code study (outside CI, through the pipeline): the same case files run by
# the core and by YADE (yade_cases/run_case.py), compared by `pipeline compare`. Sized so that no
# YADE run takes more than ~15 min here (yade_cases/README.md throughputs; docs/pipeline.md).
CROSSCODE_SWEEPS = ("viscel_deposition", "viscel_spreading", "viscel_repose", "paper_spreading")
CROSSCODE_NAME = "crosscode"  # the first word of every cross-code case's name: how the database tells them apart
CROSSCODE_DEPOSITION_PSI = 4.0  # with fines, so the deposition is not the spreading case's own deposited stage
VISCEL_MODEL = {"profile": "yade_viscel", "rolling": "none", "adhesion": "none"}
# yade_viscel has no rolling resistance: a heap never comes to rest, so each settling phase runs
# to max_time (0.3 s: ~1.3e6 steps each at quick scale, YADE about half an hour); 20 ms each
# keeps a quick repose at ~0.8e6 steps (~6 min in YADE), as the hand-run comparison did
VISCEL_REPOSE_SETTLE_CAP = "20 ms"
# a deposition with fines (dt ~1e-7 s) that is not at rest by 50 ms stops there (settled: false
# in run.json): at most ~5e5 steps, ~5 min in YADE for the ~300 particles at Psi = 4%
VISCEL_DEPOSITION_CAP = "50 ms"
# the paper profile costs YADE ~5e4 particle-steps/s (Python engines): the full smoke spreading
# would take about an hour, so it is shortened as the CI spreading test (deposition 4 ms, 2 blade
# stages 50 um apart, 150 um of travel: ~9e4 steps, ~2 min)
PAPER_SPREADING_SHORT = {"deposition": {"max_time": "4 ms"},
                         "spreading": {"stages": 2, "stage_spacing": "50 um", "max_travel": "150 um"}}


def crosscode_study(scale: str = "quick", seeds: int = 3, only: list[str] | None = None) -> list[CaseSpec]:
    """The cross-code cases: deposition (Psi = 4%, stopped after deposition), spreading
    (Psi = 0) and repose in `yade_viscel` at `scale`, and the spreading in `paper` at smoke
    scale whatever `scale` is (shortened); seeds 1..seeds each."""
    chosen = _chosen_sweeps(scale, seeds, only, CROSSCODE_SWEEPS)
    cases: list[CaseSpec] = []
    for sweep in CROSSCODE_SWEEPS:
        if sweep not in chosen:
            continue
        for seed in range(1, seeds + 1):
            if sweep == "viscel_deposition":
                psi, case_scale = CROSSCODE_DEPOSITION_PSI, scale
                doc = {"case_type": "spreading", "fine_fraction": round(psi / 100.0, 12), "model": dict(VISCEL_MODEL),
                       "deposition": {"max_time": VISCEL_DEPOSITION_CAP}, "spreading": {"stop_after_deposition": True}}
            elif sweep == "viscel_spreading":
                psi, case_scale = 0.0, scale
                doc = {"case_type": "spreading", "fine_fraction": 0.0, "model": dict(VISCEL_MODEL)}
            elif sweep == "viscel_repose":
                psi, case_scale = None, scale
                doc = {"case_type": "repose", "model": dict(VISCEL_MODEL),
                       "deposition": {"max_time": VISCEL_REPOSE_SETTLE_CAP}}
            else:
                psi, case_scale = 0.0, "smoke"
                doc = {"case_type": "spreading", "fine_fraction": 0.0, "model": {"profile": "paper"},
                       **{k: dict(v) for k, v in PAPER_SPREADING_SHORT.items()}}
            what = sweep.replace("_", " ") + ("" if psi is None else f" Psi={psi:g}%")
            doc.update(name=f"{CROSSCODE_NAME} {what}", scale=case_scale, seed=seed)
            psi_part = "" if psi is None else f"-psi{_psi_label(psi)}"
            cases.append(CaseSpec(f"{CROSSCODE_NAME}-{sweep}{psi_part}-{case_scale}-s{seed}", sweep,
                                  "profile", doc["model"]["profile"], seed, doc))
    return cases


STUDIES = {"paper": paper_study, "crosscode": crosscode_study}
STUDY_SWEEPS = {"paper": SWEEPS, "crosscode": CROSSCODE_SWEEPS}


def sweep_of_canonical(canonical: dict) -> str | None:
    """The sweep a canonical case belongs to, from its parameters alone (the database keeps the
    canonical form, not our labels). A cross-code case belongs to its own sweep, never to the
    paper's (its yade_viscel physics or shortened run would pollute the paper's figures)."""
    kind = canonical.get("case_type")
    if str(canonical.get("name", "")).split(" ")[0] == CROSSCODE_NAME:
        if canonical.get("model", {}).get("profile") == "paper":
            return "paper_spreading"
        if kind == "spreading":
            return "viscel_deposition" if canonical.get("spreading", {}).get("stop_after_deposition") else "viscel_spreading"
        return "viscel_repose" if kind == "repose" else None
    if canonical.get("model", {}).get("profile", "paper") != "paper":
        return None  # not a paper-study case
    if kind == "spreading":
        return "force_ratios" if canonical.get("spreading", {}).get("stop_after_deposition") else "spreading"
    if kind == "repose":
        return "repose"
    if kind == "adhesion":
        return "escape" if canonical.get("mode") == "escape" else "tapoff"
    return None
