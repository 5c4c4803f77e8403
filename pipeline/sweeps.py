"""The paper study's and the cross-code study's sweeps (docs/study.md, "Sweeps";
docs/pipeline.md): each a sweep file of pipeline/sweep_files/ (read and expanded into case-file
documents by pipeline/sweep_file.py, as a user's sweep file is), composed here into studies, and
told apart again from the canonical form (`sweep_of_canonical`).

Only the parameters a sweep varies are written; everything else is the case type's default
(docs/case_files.md), so the canonical form and the case id come from the solver, never from
here (`fineflow case FILE`)."""
from __future__ import annotations

from . import sweep_file
from .overrides import base_name
from .sweep_file import NAME_WORD as USER_SWEEP_WORD, SCALES, CaseSpec  # noqa: F401 (re-exported)

# The repose sweeps' powders: the baseline (sweep `repose`) and the fine powders (sweep
# `repose_fines`, pipeline/sweep_files/repose_fines.json)
REPOSE_POWDERS = ("baseline", "fines", "pda45")


def repose_sweep(powder: str) -> str:
    return "repose" if powder == "baseline" else "repose_fines"


SWEEPS = ("spreading", "force_ratios", "repose", "repose_fines", "escape", "tapoff")
# Variant sweeps (docs/study.md, "What makes the bed"): the quick-or-paper spreading case at
# Psi = 0 with one group of case keys changed, against the unchanged case (the spreading sweep's
# own Psi = 0 cases, so both share their runs and case ids). Run only when --only names them:
# they answer what moves the bed, not what the paper reports.
VARIANT_SWEEP_NAMES = ("process_window", "sensitivity", "open_choices", "parameter_pairs")


def _variants(name: str) -> tuple:
    """(variant, what it is, the case keys it sets) of each point of a variant sweep."""
    sweep = sweep_file.builtin(name)
    names = sweep["builtin"]["case_names"]
    return tuple((p["name"], names[p["name"]].split(" ", 1)[1], p["set"]) for p in sweep["points"])


VARIANT_SWEEPS = {name: _variants(name) for name in VARIANT_SWEEP_NAMES}
# no random input: one seed says all (the sweep file fixes its seeds)
SINGLE_SEED_SWEEPS = tuple(name for name in SWEEPS if sweep_file.builtin(name)["seeds"] == 1)


def variant_cases(sweep: str, scale: str, seeds: int) -> list[CaseSpec]:
    """The unchanged Psi = 0 spreading case (labelled as the spreading sweep's) and each variant of
    `sweep`, seeds 1..seeds."""
    return sweep_file.cases(sweep_file.builtin(sweep), scale, seeds)


def variant_of_canonical(canonical: dict) -> tuple[str, str] | None:
    """(sweep, variant label) of a variant case, from the name its document was given; None for
    any other case (the unchanged case is the spreading sweep's own)."""
    name = base_name(canonical.get("name"))  # less the keys a study set
    sweep, _, what = name.partition(" ")
    for variant, text, _keys in VARIANT_SWEEPS.get(sweep, ()):
        if text == what:
            return sweep, variant
    return None


def _chosen_sweeps(scale: str, seeds: int, only: list[str] | None, sweeps, optional=()) -> list[str]:
    """A study's arguments checked: the sweeps --only picks (all but the optional ones when
    none), naming what is allowed."""
    if scale not in SCALES:
        raise ValueError(f"--scale: is {scale!r}, allowed {', '.join(SCALES)}")
    if seeds < 1:
        raise ValueError(f"--seeds: is {seeds}, allowed >= 1")
    chosen = list(only) if only else list(sweeps)
    for name in chosen:
        if name not in sweeps and name not in optional:
            raise ValueError(f"--only: is {name!r}, allowed {', '.join((*sweeps, *optional))}")
    return chosen


def _expand(names, chosen: list[str], scale: str, seeds: int) -> list[CaseSpec]:
    """The chosen sweeps' cases in the study's order (whatever order --only lists them in); a case
    two sweeps share (the unchanged case of the variant sweeps) once, with the first."""
    cases: list[CaseSpec] = []
    for name in names:
        if name in chosen:
            known = {c.label for c in cases}
            cases += [c for c in sweep_file.cases(sweep_file.builtin(name), scale, seeds) if c.label not in known]
    return cases


def paper_study(scale: str = "quick", seeds: int = 3, only: list[str] | None = None) -> list[CaseSpec]:
    """Every case of the paper study at one scale, seeds 1..seeds per point, in a stable order."""
    chosen = _chosen_sweeps(scale, seeds, only, SWEEPS, VARIANT_SWEEP_NAMES)
    return _expand((*SWEEPS, *VARIANT_SWEEP_NAMES), chosen, scale, seeds)


# The main job's study (scripts/run-main; docs/pipeline.md, "The study `main`"): the paper study's
# cases at the points its headline claims are judged on (pipeline/analysis.py, the rows marked
# `headline`), each at seeds 1..--seeds (3 by default), so that every headline row rests on an
# interval, in about 3 h on 2 cores at quick scale. The same cases as the paper study's (labels,
# case ids), fewer points: psi and xi at Psi = 0, the optimum 1.5% and 3.8%, Rbar_eq at 0 and 4%
# (and its trend over the four); gamma_f and gamma_e at 4% and over the paper's 0-20% (three
# points for the trend); the repose contrast (0.5 against 1.0 nm) of the baseline and of the fines;
# the escape test (one run). The tap-off and the pda45 repose (2.3x the fines' cost) run in the
# paper study only.
MAIN_POINTS = {"spreading": ("psi0", "psi1p5", "psi3p8", "psi4"),
               "force_ratios": ("psi0", "psi4", "psi20"),
               "repose": ("z0-0p5nm", "z0-1nm"),
               "repose_fines": ("fines-z0-0p5nm", "fines-z0-1nm"),
               "escape": ("z0-0p7nm",)}
MAIN_SWEEPS = tuple(MAIN_POINTS)


def main_study(scale: str = "quick", seeds: int = 3, only: list[str] | None = None) -> list[CaseSpec]:
    """The paper study's cases at MAIN_POINTS, seeds 1..seeds per point, in the paper study's order."""
    chosen = _chosen_sweeps(scale, seeds, only, MAIN_SWEEPS)
    return [c for name in SWEEPS if name in chosen
            for c in sweep_file.cases(sweep_file.builtin(name), scale, seeds, list(MAIN_POINTS[name]))]


# The cross-code study (outside CI, through the pipeline): the same case files run by
# the core and by YADE (yade_cases/run_case.py), compared by `pipeline compare`. Sized so that no
# YADE run takes more than ~15 min here (yade_cases/README.md throughputs; docs/pipeline.md).
CROSSCODE_SWEEPS = ("viscel_deposition", "viscel_spreading", "viscel_repose", "paper_spreading")
CROSSCODE_NAME = "crosscode"  # the first word of every cross-code case's name: how the database tells them apart
# Where the bed is made: the whole spreading case (Psi = 0) at the study's scale in the paper's
# model, without and with vdW; run only when --only names them (hours of YADE each)
CROSSCODE_BED_SWEEPS = ("paper_novdw_spreading", "paper_vdw_spreading")
# The paper's model on whole smoke cases in both codes, where the paper's contrasts are; run only
# when named
CROSSCODE_SMOKE_POINTS = ("paper_smoke_spreading", "paper_smoke_repose")


def crosscode_study(scale: str = "quick", seeds: int = 3, only: list[str] | None = None) -> list[CaseSpec]:
    """The cross-code cases: deposition (Psi = 4%, stopped after deposition), spreading
    (Psi = 0) and repose in `yade_viscel` at `scale`, and the spreading in `paper` at smoke
    scale whatever `scale` is (shortened); with --only, the whole spreading case at `scale`
    in `paper` without and with vdW, and the paper study's smoke cases; seeds 1..seeds each."""
    chosen = _chosen_sweeps(scale, seeds, only, CROSSCODE_SWEEPS, (*CROSSCODE_BED_SWEEPS, *CROSSCODE_SMOKE_POINTS))
    return _expand((*CROSSCODE_SWEEPS, *CROSSCODE_BED_SWEEPS, *CROSSCODE_SMOKE_POINTS), chosen, scale, seeds)


STUDIES = {"paper": paper_study, "crosscode": crosscode_study, "main": main_study}
STUDY_SWEEPS = {"paper": SWEEPS, "crosscode": CROSSCODE_SWEEPS, "main": MAIN_SWEEPS}  # what a study runs without --only
STUDY_OPTIONAL_SWEEPS = {"paper": VARIANT_SWEEP_NAMES, "crosscode": (*CROSSCODE_BED_SWEEPS, *CROSSCODE_SMOKE_POINTS),
                         "main": ()}  # only when named


def sweep_of_canonical(canonical: dict) -> str | None:
    """The sweep a canonical case belongs to, from its parameters alone (the database keeps the
    canonical form, not our labels). A cross-code case belongs to its own sweep, never to the
    paper's (its yade_viscel physics or shortened run would pollute the paper's figures)."""
    kind = canonical.get("case_type")
    words = base_name(canonical.get("name")).split(" ")
    if words[0] == USER_SWEEP_WORD and len(words) >= 3:
        return words[1]  # a user's sweep (pipeline/sweep_file.py): never a point of the paper's
    if str(canonical.get("name", "")).split(" ")[0] == CROSSCODE_NAME:
        # a cross-code case is named "crosscode <its sweep, words for underscores> ...": the
        # longest sweep name that starts it (paper_novdw_spreading before paper_spreading)
        words = str(canonical["name"]).split(" ")[1:]
        named = [s for s in (*CROSSCODE_SWEEPS, *CROSSCODE_BED_SWEEPS, *CROSSCODE_SMOKE_POINTS)
                 if words[:len(s.split("_"))] == s.split("_")]
        return max(named, key=len) if named else None
    first_word = str(canonical.get("name", "")).split(" ")[0]
    if first_word in VARIANT_SWEEPS and kind == "spreading":
        return first_word  # a variant: never a point of the paper's own sweeps
    if canonical.get("model", {}).get("profile", "paper") != "paper":
        return None  # not a paper-study case
    if kind == "spreading":
        return "force_ratios" if canonical.get("spreading", {}).get("stop_after_deposition") else "spreading"
    if kind == "repose":
        psd = canonical.get("powders", {}).get("coarse", {}).get("psd", {})
        name = psd.get("name") if isinstance(psd, dict) else psd
        return repose_sweep(name or "baseline")
    if kind == "adhesion":
        return "escape" if canonical.get("mode") == "escape" else "tapoff"
    return None
