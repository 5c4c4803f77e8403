"""The study report: report/index.html and report/report.md (provenance, the comparison with
the paper, the figures, the failed cases, the cost of each case)."""
from __future__ import annotations

import html
import os
import time
from pathlib import Path

from . import db as results
from . import paper_values as paper
from . import paper_scale
from .analysis import (INCONCLUSIVE, NO_PAPER_SCALE_RUNS, NOT_REPRODUCED, REPRODUCED, Comparison, comparison_table,
                       select_runs, sweep_x)
from .solvers import same_code_version


def _yes_no(v) -> str:
    return {True: "yes", False: "no", None: "n/a"}[v]


def _seconds(s) -> str:
    return "" if s is None else f"{s:.1f}"


def _rate(r) -> str:
    return "" if r is None else f"{r:.3g}"


VERDICTS = (REPRODUCED, NOT_REPRODUCED, INCONCLUSIVE)


def paper_scale_verdict(c: Comparison) -> str:
    """The "verdict at paper scale" cell: the verdict, the runs it rests on and its basis."""
    if c.paper_scale_verdict == NO_PAPER_SCALE_RUNS:
        return NO_PAPER_SCALE_RUNS
    inside = {True: "; the paper's value lies inside that interval",
              False: "; the paper's value lies outside that interval", None: ""}[c.paper_scale_within_noise]
    runs = f" ({c.paper_scale_support})" if c.paper_scale_support else ""
    return f"**{c.paper_scale_verdict}**{runs}: {c.paper_scale_basis}{inside}"


def comparison_lines(rows: list[Comparison]) -> list[str]:
    """The comparison table in Markdown, then the count of each verdict (ours, at paper scale)."""
    md = ["| quantity | ours | paper | paper scale (our reference runs) | agree | within seed noise | verdict | "
          "statistical basis | scale, seeds | verdict at paper scale | note |",
          "|---|---|---|---|---|---|---|---|---|---|---|"]
    for c in rows:
        md.append(f"| {c.quantity} | {c.ours} | {c.paper} | {c.paper_scale or '-'} | {_yes_no(c.agree)} | "
                  f"{_yes_no(c.within_noise)} | **{c.verdict}** | {c.basis} | {c.support} | "
                  f"{paper_scale_verdict(c)} | {c.note} |")
    counts = {v: sum(c.verdict == v for c in rows) for v in VERDICTS}
    at_paper = {v: sum(c.paper_scale_verdict == v for c in rows) for v in VERDICTS + (NO_PAPER_SCALE_RUNS,)}
    md += ["", "Verdicts: " + ", ".join(f"{n} {v}" for v, n in counts.items()) + f" of {len(rows)} rows. "
           "At paper scale: " + ", ".join(f"{n} {v}" for v, n in at_paper.items() if v != NO_PAPER_SCALE_RUNS)
           + f"; {at_paper[NO_PAPER_SCALE_RUNS]} rows without paper-scale runs."]
    return md


def build(db_path: Path, out_dir: Path, study: str | None = None, solver: str = "core",
          code_version: str | None = None, pipeline_failures: list[dict] | None = None,
          paper_comparison: bool = True) -> Path:
    """Write the report from the database; returns the index.html path. Without
    paper_comparison (the cross-code study: its cases are not the paper's) the comparison with
    the paper and the figures are left out; the rest (provenance, failures, cost) is the same."""
    out_dir = Path(out_dir)
    all_runs = results.load_runs(db_path, study=study)
    chosen = select_runs(all_runs, solver=solver, code_version=code_version)
    fallback = None
    if not chosen and code_version is not None:
        # e.g. a binary older than the source tree: show what there is, and say so
        chosen = select_runs(all_runs, solver=solver)
        fallback = (f"No completed {solver} run of code version `{code_version}` in the database: the report shows "
                    f"the newest run of each case instead (code versions below).")
    figures, figure_errors, rows = {}, {}, []
    if paper_comparison:
        from .figures import draw_all  # matplotlib: loaded only when there are figures to draw
        figures, figure_errors = draw_all(chosen, db_path, out_dir / "figures")
        rows = comparison_table(chosen, paper_scale.load())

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

    md = [f"# fineflow study report{': ' + study if study else ''}", "",
          f"Generated {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())} from `{db_path}` by "
          f"`python3 -m pipeline`. Solver shown: **{solver}**.", ""] + ([fallback, ""] if fallback else []) + [
          "## Provenance", ""]
    md += [f"- cases: {len({r.case_id for r in chosen})} completed runs shown, {len(failed)} failed runs recorded"]
    for v in versions:
        md.append(f"- code version `{v[0]}` (commit `{v[1]}`, dirty {v[2]}, {v[3]}, {v[4]})")
    for s in solvers:
        md.append(f"- solver {s[0]} `{s[1]}`")
    md.append(f"- hosts: {', '.join(hosts) or 'none'}")
    scales = sorted({r.scale for r in chosen if r.scale})
    md.append(f"- scales: {', '.join(scales) or 'none'}; seeds per point: "
              f"{max([r.seed or 1 for r in chosen], default=0)}")
    if not paper_comparison:
        md += ["", "No comparison with the paper and no figures: these cases are not the paper's "
               "(the comparison of the two solvers is compare.md).", ""]
    else:
        md += ["", "## Comparison with the paper", "",
               f"Paper values: {paper.SOURCE}. Ours: mean of the seeds ± the 95% t-interval. "
               "'Within seed noise': the paper's value lies inside our interval (for trends and optima: "
               "whether our effect stands out of the noise, as noted). The verdict rests on the statistical "
               "basis beside it: **reproduced** when our interval (or a trend's slope interval) lies on the "
               "paper's side, **not reproduced** when it lies wholly on the other side, **inconclusive** when "
               "it straddles the line or a point has one seed. It holds for the scale and seeds named "
               "(`quick` keeps the paper's experiment, validated against paper-scale runs; `smoke` does "
               "not: its spreading pile is about 1.6 gaps tall and lays a starved layer, so smoke bed "
               "metrics are not the paper's; docs/case_files.md, \"Scales and costs\").", "",
               "'Paper scale': our paper-scale reference runs (data/reference/paper_scale, each with the code version "
               "it records; per Psi the seeds' mean ± 95% t-interval and which seeds), against which the reduced "
               "scale was validated.", "",
               "'Verdict at paper scale': the row's rule and statistics applied to the paper-scale reference runs "
               "alone (the mean and 95% t-interval of each Psi's seeds, in place of ours), with the runs it rests "
               "on and its basis. They are spreading cases at a few Psi values with few seeds: a row that needs a "
               "Psi value they lack, three Psi values for a trend or two seeds for an interval is inconclusive "
               "there, and says why; a row whose metric none of them has says 'no paper-scale runs'. It is a "
               "second judgement beside ours and does not change ours.", ""]
        md += comparison_lines(rows)
        md += ["", "## Figures", ""]
        for name, paths in figures.items():
            png = os.path.relpath(paths[0], out_dir)
            svg = os.path.relpath(paths[1], out_dir)
            md.append(f"![{name}]({png}) ([SVG]({svg}))")
            md.append("")
        for name, err in figure_errors.items():
            md.append(f"- {name} could not be drawn: {err}")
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


def _inline(text: str) -> str:
    """The little inline markdown the report uses: `code`, **bold**, links and images."""
    import re
    out = html.escape(text, quote=False)
    out = re.sub(r"!\[([^\]]*)\]\(([^)]+)\)", r'<img alt="\1" src="\2" style="max-width:100%">', out)
    out = re.sub(r"\[([^\]]+)\]\(([^)]+)\)", r'<a href="\2">\1</a>', out)
    out = re.sub(r"`([^`]+)`", r"<code>\1</code>", out)
    return re.sub(r"\*\*([^*]+)\*\*", r"<b>\1</b>", out)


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
            body.append("<tr>" + "".join(f"<{tag}>{_inline(c)}</{tag}>" for c in cells) + "</tr>")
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
    style = ("body{font-family:sans-serif;max-width:1200px;margin:2em auto;padding:0 1em}"
             "table{border-collapse:collapse;font-size:90%}td,th{border:1px solid #ccc;padding:3px 6px}"
             "th{background:#eee}code{font-size:90%}")
    return (f"<!DOCTYPE html>\n<html><head><meta charset='utf-8'><title>{html.escape(title)}</title>"
            f"<style>{style}</style></head><body>\n" + "\n".join(body) + "\n</body></html>\n")
