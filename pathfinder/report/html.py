"""Self-contained HTML reports of ``pathfinder bench --report`` and ``pathfinder tune --report``.

One file, its CSS inline and its charts inline SVG (``pathfinder.report.svg``):
it opens from a USB stick at the arena with no network, and nothing in it
points anywhere else.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from html import escape
from typing import Any

from pathfinder.report.runs import PHASES, failures, grouped, median, ordered, per_cell
from pathfinder.report.svg import Series, bar_chart, stacked_bars
from pathfinder.results import Outcome

_CSS = """
body { font: 14px/1.45 system-ui, sans-serif; margin: 24px auto; max-width: 1100px;
       color: #222; padding: 0 16px; }
h1 { font-size: 22px; } h2 { font-size: 17px; margin-top: 32px; border-bottom: 1px solid #ddd; }
.meta { color: #555; } .note { color: #555; font-size: 13px; }
table { border-collapse: collapse; margin: 8px 0; font-variant-numeric: tabular-nums; }
th, td { padding: 3px 8px; border-bottom: 1px solid #eee; text-align: right; }
th:first-child, td:first-child, td.text, th.text { text-align: left; }
tr.failed td { color: #b00000; }
.better { color: #00704a; } .worse { color: #b00000; }
.scroll { overflow-x: auto; }
svg { display: block; margin: 8px 0; }
svg .title { font-weight: 600; font-size: 14px; }
svg .tick, svg .legend, svg .unit { font-size: 12px; fill: #333; }
svg .small { font-size: 10px; fill: #555; } svg .na { font-size: 10px; fill: #999; }
svg .fail { font-size: 12px; font-weight: 700; }
svg .grid { stroke: #e5e5e5; }
"""


def page(title: str, meta: str, sections: Sequence[tuple[str, str]]) -> str:
    body = "\n".join(f"<h2>{escape(h)}</h2>\n{content}" for h, content in sections)
    return (
        "<!doctype html>\n"
        f'<html lang="en"><head><meta charset="utf-8"><title>{escape(title)}</title>'
        f'<meta name="viewport" content="width=device-width, initial-scale=1">'
        f"<style>{_CSS}</style></head>\n<body>\n<h1>{escape(title)}</h1>\n"
        f'<p class="meta">{meta}</p>\n{body}\n</body></html>\n'
    )


def _num(v: float | None, digits: int = 1) -> str:
    return "–" if v is None or not math.isfinite(v) else f"{v:.{digits}f}"


def _delta(v: float | None, ref: float | None) -> str:
    if v is None or ref is None or not ref:
        return "<td>–</td>"
    d = v - ref
    cls = "better" if d < 0 else "worse" if d > 0 else ""
    return f'<td class="{cls}">{d:+.1f} ({d / ref:+.1%})</td>'


def run_sections(runs: Sequence[dict[str, Any]], *, key: str = "variant") -> list[tuple[str, str]]:
    """The charts and tables every report has: time per maze, per phase, per cell, failures.

    ``runs`` are run summaries with ``maze`` and ``key`` (the config or strategy
    they ran with); the first variant is the reference of the deltas.
    """
    groups = grouped(runs, key)
    variants = ordered(str(r.get(key, "")) for r in runs)
    mazes = ordered(r["maze"] for r in runs)
    categories = [*mazes, "ALL"] if len(mazes) > 1 else mazes

    def rows(variant: str, maze: str) -> list[dict[str, Any]]:
        if maze == "ALL":
            return [r for r in runs if str(r.get(key, "")) == variant]
        return groups.get((variant, maze), [])

    time_series = []
    cell_series = []
    for v in variants:
        values, failed, notes, cell = [], [], [], []
        for m in categories:
            rs = rows(v, m)
            values.append(median(r["sim_time_s"] for r in rs))
            failed.append(sum(1 for r in rs if failures(r)))
            notes.append(f"{len(rs)} runs, median")
            cell.append(median(c for r in rs if (c := per_cell(r)) is not None))
        time_series.append(Series(v, values, failed, notes))
        cell_series.append(Series(v, cell, failed, notes))
    phase_values: dict[tuple[str, str, str], float | None] = {}
    for v in variants:
        for m in categories:
            for phase_key, phase_name in PHASES:
                phase_values[(m, v, phase_name)] = median(
                    t
                    for r in rows(v, m)
                    if (t := (r.get("phase_times") or {}).get(phase_key)) is not None
                )
    sections = [
        (
            "Robot time per maze",
            bar_chart(
                "Robot time per maze (median of the runs; ✗n: n failed runs)",
                categories,
                time_series,
                "robot s",
            )
            + _summary_table(variants, categories, rows),
        ),
        (
            "Robot time per phase",
            stacked_bars(
                "Robot time per phase (medians)",
                categories,
                variants,
                [name for _, name in PHASES],
                phase_values,
                "robot s",
            ),
        ),
        (
            "Robot time per cell",
            bar_chart(
                "Robot seconds per cell moved (median of the runs that came home)",
                categories,
                cell_series,
                "s / cell",
            ),
        ),
        ("Failed runs", _failure_table(runs, key)),
    ]
    return sections


def _summary_table(variants: list[str], categories: list[str], rows: Any) -> str:
    ref = variants[0]
    head = (
        "<tr><th>maze</th><th class=text>config</th><th>runs</th><th>home</th>"
        "<th>failed</th><th>median robot s</th><th>Δ vs " + escape(ref) + "</th>"
        "<th>to target</th><th>proving</th><th>return</th><th>s/cell</th></tr>"
    )
    out = [f'<div class="scroll"><table>{head}']
    for m in categories:
        ref_median = median(r["sim_time_s"] for r in rows(ref, m))
        for v in variants:
            rs = rows(v, m)
            if not rs:
                continue
            med = median(r["sim_time_s"] for r in rs)
            n_failed = sum(1 for r in rs if failures(r))
            phases = [
                median(t for r in rs if (t := (r.get("phase_times") or {}).get(k)) is not None)
                for k, _ in PHASES
            ]
            home = sum(1 for r in rs if r.get("outcome") == Outcome.HOME)
            out.append(
                f'<tr class="{"failed" if n_failed else ""}"><td>{escape(m)}</td>'
                f'<td class="text">{escape(v)}</td><td>{len(rs)}</td><td>{home}</td>'
                f"<td>{n_failed}</td><td>{_num(med)}</td>"
                + (_delta(med, ref_median) if v != ref else "<td></td>")
                + "".join(f"<td>{_num(p)}</td>" for p in phases)
                + f"<td>{_num(median(c for r in rs if (c := per_cell(r)) is not None), 2)}</td>"
                "</tr>"
            )
    out.append("</table></div>")
    out.append(
        '<p class="note">All times are robot (simulated) seconds, medians over the runs. '
        "A failed run is one not home, not home by the true shortest route, with a collision "
        "or with a map error.</p>"
    )
    return "".join(out)


def _failure_table(runs: Sequence[dict[str, Any]], key: str) -> str:
    bad = [(r, why) for r in runs if (why := failures(r))]
    if not bad:
        return (
            '<p class="none">No run failed: every run came home by the true shortest route, '
            "with no collision and a correct map.</p>"
        )
    out = [
        '<div class="scroll"><table><tr><th>maze</th><th class=text>config</th><th>seed</th>'
        "<th>robot s</th><th class=text>why</th></tr>"
    ]
    for r, why in bad:
        out.append(
            f'<tr class="failed"><td>{escape(r["maze"])}</td>'
            f'<td class="text">{escape(str(r.get(key, "")))}</td><td>{r.get("seed", "")}</td>'
            f'<td>{_num(r.get("sim_time_s"))}</td><td class="text">{escape("; ".join(why))}</td>'
            "</tr>"
        )
    out.append("</table></div>")
    return "".join(out)


def bench_report(runs: Sequence[dict[str, Any]], meta: str) -> str:
    return page("pathfinder bench", escape(meta), run_sections(runs))
