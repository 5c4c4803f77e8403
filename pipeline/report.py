"""The study report: report/index.html and report/report.md (provenance, the comparison with
the paper, the figures, the failed cases, the cost of each case)."""
from __future__ import annotations

import html
import os
import time
from pathlib import Path

from . import db as results
from . import overrides
from . import paper_values as paper
from . import paper_scale
from .analysis import NOT_RUN, VERDICTS, Comparison, bottom_line, comparison_table, select_runs
from .points import sweep_x
from .solvers import same_code_version
from .sweeps import VARIANT_SWEEPS


def _seconds(s) -> str:
    return "" if s is None else f"{s:.1f}"


def _rate(r) -> str:
    return "" if r is None else f"{r:.3g}"


def _cell(text: str) -> str:
    """A table cell's text: no pipe, no line break."""
    return str(text).replace("|", "/").replace("\n", " ")


def kept_cell(judged: Comparison | None) -> str:
    """A kept-runs verdict cell (paper scale, YADE): the verdict, the runs it rests on and its basis."""
    if judged is None:
        return f"**{NOT_RUN}**"
    runs = f" ({judged.support})" if judged.support else ""
    return f"**{judged.verdict}**{runs}: {judged.basis}"


def paper_scale_verdict(c: Comparison) -> str:
    """The "verdict at paper scale" cell."""
    return kept_cell(c.at_paper_scale)


def _ours(judged: Comparison | None) -> str:
    """A bottom-line "ours" cell: the judged value and that runs' own verdict, or "not run"."""
    if judged is None or judged.verdict == NOT_RUN:
        return "not run"
    return f"{judged.value} ({judged.verdict})"


def counts(verdicts) -> str:
    """'2 reproduced, 1 not reproduced, 0 inconclusive, 3 not run' (each verdict in bold)."""
    verdicts = list(verdicts)
    return ", ".join(f"{sum(v == w for v in verdicts)} **{w}**" for w in VERDICTS)


def bottom_line_lines(rows: list[Comparison], study_scale: str = "") -> list[str]:
    """The bottom line in Markdown: one row per claim, with the paper's value, ours on each set of
    runs, and the one verdict (analysis.bottom_line) with its basis and the runs it rests on."""
    decided = [bottom_line(c) for c in rows]
    md = [f"Of {len(rows)} claims of the paper: " + counts(j.verdict for _, j in decided) + ". "
          "Each verdict rests on the paper-scale runs where they judge the claim (this study's, else the kept "
          "reference runs, core then YADE), else on this study's runs at its scale; \"not run\" is never counted "
          "as inconclusive. The rule of each claim is in the detailed table below.", "",
          f"| claim | paper | ours: this study{' (' + study_scale + ')' if study_scale else ''} | ours: paper scale "
          "(kept runs) | ours: YADE (kept runs) | verdict, its basis and runs |",
          "|---|---|---|---|---|---|"]
    for c, (source, judged) in zip(rows, decided):
        runs = f" ({judged.support})" if judged.support else ""
        basis = f"{source}{runs}: {judged.basis}"
        if judged.verdict == NOT_RUN:  # what each set of runs lacks
            basis = "; ".join(f"{what}: {j.basis}" for what, j in (("this study", c), ("paper scale", c.at_paper_scale),
                                                                  ("YADE", c.from_yade)) if j is not None)
        md.append(f"| {_cell(c.quantity)} | {_cell(c.paper)} | {_cell(_ours(c))} | {_cell(_ours(c.at_paper_scale))} | "
                  f"{_cell(_ours(c.from_yade))} | **{judged.verdict}** {_cell(basis)} |")
    return md


def comparison_lines(rows: list[Comparison]) -> list[str]:
    """The detailed comparison table in Markdown, then the count of each verdict per set of runs."""
    md = ["| quantity | paper | ours (this study) | verdict | statistical basis | scale, seeds | "
          "paper scale (our reference runs) | verdict at paper scale | verdict from YADE | note |",
          "|---|---|---|---|---|---|---|---|---|---|"]
    for c in rows:
        md.append(f"| {_cell(c.quantity)} | {_cell(c.paper)} | {_cell(c.ours)} | **{c.verdict}** | {_cell(c.basis)} | "
                  f"{_cell(c.support)} | {_cell(c.paper_scale or '-')} | {_cell(paper_scale_verdict(c))} | "
                  f"{_cell(kept_cell(c.from_yade))} | {_cell(c.note)} |")
    md += ["", f"This study: {counts(c.verdict for c in rows)}. At paper scale (kept runs): "
           f"{counts(c.at_paper_scale.verdict for c in rows)}. From YADE (kept runs): "
           f"{counts(c.from_yade.verdict for c in rows)}. Of {len(rows)} rows."]
    return md


def points_lines(runs) -> list[str]:
    """A user's sweep (pipeline/sweep_file.py): per metric@stage, each point's seed mean ± its
    95% t-interval (n seeds), the points by name; none for other studies."""
    from .stats import estimate
    from .sweeps import USER_SWEEP_WORD
    points: dict[str, list] = {}
    for r in sorted(runs, key=lambda r: r.run_id):
        words = overrides.base_name(r.canonical.get("name")).split(" ")
        if len(words) >= 3 and words[0] == USER_SWEEP_WORD:
            points.setdefault((words[1], " ".join(words[2:])), []).append(r)
    if not points:
        return []
    one_sweep = len({sweep for sweep, _ in points}) == 1
    points = {(p if one_sweep else f"{sweep} {p}"): rs for (sweep, p), rs in sorted(points.items())}
    keys = sorted({k for rs in points.values() for r in rs for k, v in r.metrics.items()
                   if isinstance(v[0], (int, float))}, key=lambda k: (k[1], k[0]))
    lines = ["## Points", "",
             "Each point of the sweep file, by name: the seeds' mean ± the 95% t-interval (n seeds) of every "
             "metric (docs/metrics.md) at each stage.", "",
             "| metric@stage | " + " | ".join(f"`{p}`" for p in points) + " |",
             "|---|" + "---|" * len(points)]
    for name, stage in keys:
        cells = []
        for rs in points.values():
            e = estimate([r.value(name, stage) for r in rs])
            cells.append(e.text() if e is not None else "")
        lines.append(f"| {name}@{stage} | " + " | ".join(cells) + " |")
    return lines + [""]


def _set_text(case_keys: dict) -> str:
    return ", ".join(f"`{overrides.describe({k: v})}`" for k, v in sorted(case_keys.items()))


def variant_lines(runs, scales: list[str], out_dir: Path, case_keys: dict | None = None) -> list[str]:
    """The variant sweeps against the unchanged case (pipeline/variants.py), from this study's
    runs and the kept set data/reference/variants, at each scale that has variants; none when
    no variant ran. With keys set for the whole study, its own runs only (the kept set is of the
    unchanged cases)."""
    from . import kept_runs, variants
    pool = list(runs) + ([] if case_keys else kept_runs.load(kept_runs.REFERENCE_ROOT / "variants"))
    lines = []
    for scale in sorted({r.scale for r in pool if r.scale} | set(scales)):
        base, rows = variants.variant_rows(pool, scale, case_keys=overrides.describe(case_keys or {}))
        if not rows:
            continue
        lines += ["", f"## What makes the bed ({scale} scale, Psi = 0)", "",
                  f"Each variant of the sweeps {', '.join('`%s`' % name for name in VARIANT_SWEEPS)} against the "
                  "unchanged case: the variant's seed mean (its change ± the 95% Welch interval; bold when the "
                  "interval excludes 0), from this study's runs and those kept in data/reference/variants "
                  "(docs/study.md, \"What makes the bed\").", ""]
        lines += variants.table_markdown(base, rows, scale)
        paths = variants.process_window_figure(pool, scale, out_dir / "figures" / scale)
        if paths:
            lines += ["", f"![process window]({os.path.relpath(paths[0], out_dir)}) "
                          f"([SVG]({os.path.relpath(paths[1], out_dir)}))"]
    return lines


def crosscode_lines() -> list[str]:
    """The kept cross-code runs (data/reference/crosscode), core against YADE on the headline
    metrics; none when no case was run by both."""
    from . import compare, kept_runs
    directory = kept_runs.REFERENCE_ROOT / "crosscode"
    rows, _speed = compare.compare(None, kept=(directory,)) if directory.is_dir() else ([], [])
    lines = compare.headline_lines(rows)
    if not lines:
        return []
    return ["", "## Cross-code: the core against YADE (kept runs)", "",
            "The same case files run by both solvers (data/reference/crosscode; docs/study.md, \"Cross-code\"): "
            "seed means ± 95% t-intervals, and the difference of the means with its Welch 95% interval; "
            "**disagree** when that interval excludes 0. `pipeline compare --kept data/reference/crosscode` "
            "lists every metric.", ""] + lines


def build(db_path: Path, out_dir: Path, study: str | None = None, solver: str = "core",
          code_version: str | None = None, pipeline_failures: list[dict] | None = None,
          paper_comparison: bool = True, case_keys: dict | None = None) -> Path:
    """Write the report from the database; returns the index.html path. Without
    paper_comparison (the cross-code study: its cases are not the paper's) the comparison with
    the paper and the figures are left out; the rest (provenance, failures, cost) is the same.
    case_keys: the keys the study set in every case (--set), said first and in the provenance;
    the kept runs, of the unchanged cases, are then left out of the comparison and figures."""
    out_dir = Path(out_dir)
    all_runs = results.load_runs(db_path, study=study)
    chosen = select_runs(all_runs, solver=solver, code_version=code_version)
    fallback = None
    if not chosen and code_version is not None:
        # e.g. a binary older than the source tree: show what there is, and say so
        chosen = select_runs(all_runs, solver=solver)
        fallback = (f"No completed {solver} run of code version `{code_version}` in the database: the report shows "
                    f"the newest run of each case instead (code versions below).")
    figures, figure_errors, not_drawn, rows = {}, {}, {}, []
    if paper_comparison:
        from .figures import draw_all  # matplotlib: loaded only when there are figures to draw
        kept, kept_yade = ([], []) if case_keys else (paper_scale.load(), paper_scale.load_yade())
        figures, figure_errors, not_drawn = draw_all(chosen, db_path, out_dir / "figures", kept, kept_yade)
        rows = comparison_table(chosen, kept, kept_yade)

    compilers = {(v["code_version"], v["commit_sha"], v["dirty"], v["build_type"]): v["compiler"]
                 for v in results.fr.code_versions(db_path)}
    versions = sorted({(r.code_version, r.commit, r.dirty, r.build_type,
                        compilers.get((r.code_version, r.commit, int(r.dirty), r.build_type), "")) for r in chosen})
    hosts = sorted({r.host for r in chosen})
    solvers = sorted({(r.solver, r.solver_version) for r in chosen})
    failed = [r for r in all_runs if r.status == "failed" and (code_version is None or same_code_version(code_version, r.code_version))]
    failed_ids = {(r.case_id, r.solver) for r in failed}
    extra_failures = [f for f in (pipeline_failures or []) if (f.get("case_id"), f.get("solver")) not in failed_ids]
    cost = sorted(chosen, key=lambda r: (r.sweep or "", str(sweep_x(r)), r.seed or 0))
    scales = sorted({r.scale for r in chosen if r.scale})

    md = [f"# fineflow study report{': ' + study if study else ''}", "",
          f"Generated {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())} from `{db_path}` by "
          f"`python3 -m pipeline`; solver shown: **{solver}**; code version"
          f"{'s' if len(versions) > 1 else ''} {', '.join(f'`{v[0]}`' for v in versions) or 'none'}; scale "
          f"{', '.join(scales) or 'none'}; {len({r.case_id for r in chosen})} completed runs, {len(failed) + len(extra_failures)} "
          "failed (provenance, failures and cost below).", ""] + ([fallback, ""] if fallback else [])
    if case_keys:
        md += [f"Every case of this study has {_set_text(case_keys)} (`--set`). The kept paper-scale and YADE runs are "
               "of the unchanged cases: they are left out of the bottom line, the comparison and the figures.", ""]
    if paper_comparison:
        md += ["## Bottom line", ""] + bottom_line_lines(rows, "/".join(scales))
        md += ["", "## Comparison with the paper", "",
               f"Paper values: {paper.SOURCE}. Ours: mean of the seeds ± the 95% t-interval. "
               "Each row's verdict rests on the statistical basis beside it and follows the rule in its note: "
               "**reproduced** when our interval (or a trend's slope interval) lies on the paper's side, "
               "**not reproduced** when it lies wholly on the other side, **inconclusive** when it straddles the "
               "line or a point has one seed (the note then says which way the estimate leans), **not run** when "
               "the runs the rule needs are missing (the basis names them). It holds for the scale and seeds "
               "named (`quick` keeps the paper's experiment, validated against paper-scale runs; `smoke` does "
               "not: its spreading pile is about 1.6 gaps tall and lays a starved layer, so smoke bed "
               "metrics are not the paper's; docs/case_files.md, \"Scales and costs\").", "",
               "'Paper scale': our paper-scale reference runs (data/reference/paper_scale, each with the code version "
               "it records; per Psi the seeds' mean ± 95% t-interval and which seeds), against which the reduced "
               "scale was validated. 'Verdict at paper scale' and 'verdict from YADE': the row's rule and statistics "
               "applied to the kept paper-scale runs alone, and to the kept YADE runs (data/reference/crosscode) "
               "alone, with the runs each rests on and its basis. A row that needs a Psi value they lack, or three "
               "Psi values for a trend, is not run there, and says what is missing.", ""]
        md += comparison_lines(rows)
        md += ["", "## Figures", "",
               "Seed means with 95% t-intervals (seeds as faint dots) of this study, of the kept paper-scale "
               "runs and of the kept YADE runs, beside the paper's values.", ""]
        for name, paths in figures.items():
            png = os.path.relpath(paths[0], out_dir)
            svg = os.path.relpath(paths[1], out_dir)
            md.append(f"![{name}]({png}) ([SVG]({svg}))")
            md.append("")
        for name, why in not_drawn.items():
            md.append(f"- {name}: **not run** ({why})")
        for name, err in figure_errors.items():
            md.append(f"- {name} could not be drawn: {err}")
        md += variant_lines(all_runs, scales, out_dir, case_keys)
        if not case_keys:  # the kept cross-code runs are of the unchanged cases
            md += crosscode_lines()
    md += points_lines(chosen)
    md += ["", "## Provenance", ""]
    md += [f"- cases: {len({r.case_id for r in chosen})} completed runs shown, {len(failed)} failed runs recorded"]
    for v in versions:
        md.append(f"- code version `{v[0]}` (commit `{v[1]}`, dirty {v[2]}, {v[3]}, {v[4]})")
    for s in solvers:
        md.append(f"- solver {s[0]} `{s[1]}`")
    md.append(f"- hosts: {', '.join(hosts) or 'none'}")
    md.append(f"- case keys set in every case (`--set`): {_set_text(case_keys) if case_keys else 'none'}")
    md.append(f"- scales: {', '.join(scales) or 'none'}; seeds per point: "
              f"{max([r.seed or 1 for r in chosen], default=0)}")
    if not paper_comparison:
        md += ["", "No comparison with the paper and no figures: these cases are not the paper's"
               + (" (the comparison of the two solvers is compare.md)." if study and study.startswith("crosscode")
                  else "."), ""]
    md += ["", "## Failed cases", ""]
    if not failed and not extra_failures:
        md.append("None.")
    else:
        md += ["| case | case_id | solver | code version | error |", "|---|---|---|---|---|"]
        for r in failed:
            md.append(f"| {r.case_name} seed {r.seed} | `{r.case_id}` | {r.solver} | `{r.code_version}` | "
                      f"{(r.error or '').replace('|', '/')} |")
        for f in extra_failures:
            md.append(f"| {f.get('label')} | `{f.get('case_id')}` | {f.get('solver')} | (not ingested) | "
                      f"{(f.get('error') or '').replace('|', '/')} |")
    md += ["", "## Cost of each case", "",
           "Wall time and throughput as recorded in run.json (the machine is shared: timings are indicative).", "",
           "| case | seed | case_id | solver | threads | particles | steps | wall (s) | particle-steps/s |",
           "|---|---|---|---|---|---|---|---|---|"]
    for r in cost:
        md.append(f"| {r.case_name} | {r.seed} | `{r.case_id}` | {r.solver} | {r.threads or ''} | {r.particles or ''} | "
                  f"{r.steps or ''} | {_seconds(r.wall_seconds)} | {_rate(r.particle_steps_per_second)} |")
    total = sum(r.wall_seconds or 0.0 for r in cost)
    md += ["", f"Total wall time of the runs shown: {total:.0f} s.", ""]

    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "report.md").write_text("\n".join(md))
    index = out_dir / "index.html"
    index.write_text(_markdown_to_html("\n".join(md), f"fineflow report {study or ''}"))
    return index


VERDICT_CLASS = {v: "v-" + v.replace(" ", "-") for v in VERDICTS}


def _inline(text: str) -> str:
    """The little inline markdown the report uses: `code`, **bold**, links and images; a verdict
    in bold becomes a coloured badge."""
    import re
    out = html.escape(text, quote=False)
    out = re.sub(r"!\[([^\]]*)\]\(([^)]+)\)", r'<img alt="\1" src="\2" style="max-width:100%">', out)
    out = re.sub(r"\[([^\]]+)\]\(([^)]+)\)", r'<a href="\2">\1</a>', out)
    out = re.sub(r"`([^`]+)`", r"<code>\1</code>", out)
    out = re.sub(r"\*\*([^*]+)\*\*", r"<b>\1</b>", out)
    return re.sub(r"<b>(" + "|".join(VERDICTS) + r")</b>",
                  lambda m: f'<span class="verdict {VERDICT_CLASS[m.group(1)]}">{m.group(1)}</span>', out)


def _cell_class(cell: str) -> str:
    """A cell that opens with a verdict is tinted with its colour."""
    for v in VERDICTS:
        if cell.startswith(f"**{v}**"):
            return f' class="t-{VERDICT_CLASS[v]}"'
    return ""


def _markdown_to_html(md: str, title: str) -> str:
    body, in_list, table = [], False, []

    def flush_table():
        if not table:
            return
        body.append("<table>")
        for i, line in enumerate(table):
            if i == 1:
                continue  # the |---| rule
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            tag = "th" if i == 0 else "td"
            body.append("<tr>" + "".join(f"<{tag}{_cell_class(c) if i else ''}>{_inline(c)}</{tag}>" for c in cells)
                        + "</tr>")
        body.append("</table>")
        table.clear()

    for line in md.splitlines():
        if line.startswith("|"):
            table.append(line)
            continue
        flush_table()
        if line.startswith("- "):
            if not in_list:
                body.append("<ul>")
                in_list = True
            body.append(f"<li>{_inline(line[2:])}</li>")
            continue
        if in_list:
            body.append("</ul>")
            in_list = False
        if line.startswith("## "):
            body.append(f"<h2>{_inline(line[3:])}</h2>")
        elif line.startswith("# "):
            body.append(f"<h1>{_inline(line[2:])}</h1>")
        elif line.strip():
            body.append(f"<p>{_inline(line)}</p>")
    flush_table()
    if in_list:
        body.append("</ul>")
    # reproduced green, not reproduced red, inconclusive amber, not run grey
    colours = {"reproduced": ("#1b7f3b", "#fff", "#e6f4ea"), "not-reproduced": ("#c0392b", "#fff", "#fbe9e7"),
               "inconclusive": ("#e6a100", "#000", "#fff6dd"), "not-run": ("#8a8a8a", "#fff", "#f1f1f1")}
    style = ("body{font-family:sans-serif;max-width:1260px;margin:0.8em auto;padding:0 1em;font-size:14px}"
             "h1{font-size:1.4em;margin:0.3em 0}h2{font-size:1.2em;margin:0.8em 0 0.3em}p{margin:0.4em 0}"
             "table{border-collapse:collapse;font-size:12px}td,th{border:1px solid #ccc;padding:2px 5px;"
             "vertical-align:top}th{background:#eee}code{font-size:90%}"
             ".verdict{border-radius:3px;padding:0 4px;font-weight:bold;white-space:nowrap}"
             + "".join(f".v-{k}{{background:{bg};color:{fg}}}.t-v-{k}{{background:{tint}}}"
                       for k, (bg, fg, tint) in colours.items()))
    return (f"<!DOCTYPE html>\n<html><head><meta charset='utf-8'><title>{html.escape(title)}</title>"
            f"<style>{style}</style></head><body>\n" + "\n".join(body) + "\n</body></html>\n")
