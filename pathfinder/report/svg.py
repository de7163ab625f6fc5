"""Charts as inline SVG: the reports open anywhere, offline, with nothing to load.

A report is read on a laptop at the arena or mailed to a team mate, so it must
need no network and no plotting library in the browser: every chart here is a
static ``<svg>`` element drawn in Python.  Hovering a bar or a point shows its
exact value (an SVG ``<title>``), which is all the interactivity a results page
needs.  No ``xmlns`` attribute is written: inline SVG in HTML5 needs none, and so
a report holds no URL at all.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from html import escape

# Colour-blind-safe qualitative palette (Okabe & Ito), one colour per series.
PALETTE = ("#0072B2", "#E69F00", "#009E73", "#CC79A7", "#56B4E9", "#D55E00", "#F0E442", "#000")
FAIL = "#D00000"
MUTED = "#9a9a9a"

_W, _H = 760, 300  # a chart's size in px: fits beside nothing, readable on a laptop
_LEFT, _RIGHT, _TOP, _BOTTOM = 64, 16, 34, 64


@dataclass
class Series:
    """One named row of values, one per category (None: no value there)."""

    name: str
    values: list[float | None]
    failed: list[int] = field(default_factory=list)  # per category: how many runs failed
    notes: list[str] = field(default_factory=list)  # per category: extra hover text


def _nice_max(value: float) -> float:
    """A round axis end at or above ``value`` (1, 2, 2.5, 5 × a power of ten)."""
    if not math.isfinite(value) or value <= 0:
        return 1.0
    power = 10 ** math.floor(math.log10(value))
    for step in (1, 2, 2.5, 5, 10):
        if value <= step * power:
            return step * power
    return 10 * power


def _ticks(lo: float, hi: float, count: int = 5) -> list[float]:
    span = hi - lo
    return [lo + span * i / count for i in range(count + 1)]


def _fmt(v: float) -> str:
    if v == 0:
        return "0"
    if abs(v) >= 100:
        return f"{v:.0f}"
    if abs(v) >= 10:
        return f"{v:.1f}".rstrip("0").rstrip(".")
    return f"{v:.2f}".rstrip("0").rstrip(".")


def _open(title: str, width: int = _W, height: int = _H, kind: str = "chart") -> list[str]:
    return [
        f'<svg class="{kind}" width="{width}" height="{height}" viewBox="0 0 {width} {height}" '
        f'role="img" aria-label="{escape(title)}">',
        f'<text x="{width / 2}" y="18" text-anchor="middle" class="title">{escape(title)}</text>',
    ]


def _legend(names: Sequence[str], colours: Sequence[str], y: float, width: int = _W) -> list[str]:
    out: list[str] = []
    x = _LEFT
    for name, colour in zip(names, colours, strict=False):
        out.append(f'<rect x="{x}" y="{y - 9}" width="10" height="10" fill="{colour}"/>')
        out.append(f'<text x="{x + 14}" y="{y}" class="legend">{escape(name)}</text>')
        x += 24 + 7 * len(name)
        if x > width - 80:
            break
    return out


def _y_axis(top: float, height: float, lo: float, hi: float, unit: str, width: int) -> list[str]:
    out = []
    for t in _ticks(lo, hi):
        y = top + height - (t - lo) / (hi - lo) * height
        out.append(
            f'<line x1="{_LEFT}" x2="{width - _RIGHT}" y1="{y:.1f}" y2="{y:.1f}" class="grid"/>'
        )
        out.append(
            f'<text x="{_LEFT - 6}" y="{y + 4:.1f}" text-anchor="end" class="tick">{_fmt(t)}</text>'
        )
    out.append(
        f'<text x="14" y="{top + height / 2}" class="unit" '
        f'transform="rotate(-90 14 {top + height / 2})" text-anchor="middle">{escape(unit)}</text>'
    )
    return out


def bar_chart(title: str, categories: Sequence[str], series: Sequence[Series], unit: str) -> str:
    """Grouped bars: one group per category, one bar per series, side by side.

    A category where a series had failed runs gets a red ✗ and the count above
    its bar; a missing value is drawn as a grey "n/a" (never as a zero bar).
    """
    width = max(_W, _LEFT + _RIGHT + len(categories) * (18 * len(series) + 24))
    plot_w, plot_h = width - _LEFT - _RIGHT, _H - _TOP - _BOTTOM
    values = [v for s in series for v in s.values if v is not None and math.isfinite(v)]
    hi = _nice_max(max(values, default=1.0))
    out = _open(title, width)
    out += _y_axis(_TOP, plot_h, 0.0, hi, unit, width)
    group_w = plot_w / max(1, len(categories))
    bar_w = min(40.0, (group_w - 10) / max(1, len(series)))
    for ci, category in enumerate(categories):
        x0 = _LEFT + ci * group_w + (group_w - bar_w * len(series)) / 2
        for si, s in enumerate(series):
            x = x0 + si * bar_w
            v = s.values[ci] if ci < len(s.values) else None
            failed = s.failed[ci] if ci < len(s.failed) else 0
            note = s.notes[ci] if ci < len(s.notes) else ""
            colour = PALETTE[si % len(PALETTE)]
            if v is None or not math.isfinite(v):
                out.append(
                    f'<text x="{x + bar_w / 2:.1f}" y="{_TOP + plot_h - 4}" text-anchor="middle" '
                    f'class="na">n/a</text>'
                )
                continue
            h = max(0.5, v / hi * plot_h)
            y = _TOP + plot_h - h
            tip = f"{s.name} · {category}: {_fmt(v)} {unit}" + (f" · {note}" if note else "")
            if failed:
                tip += f" · {failed} failed"
            out.append(
                f'<rect class="bar" x="{x + 1:.1f}" y="{y:.1f}" width="{bar_w - 2:.1f}" '
                f'height="{h:.1f}" fill="{colour}"><title>{escape(tip)}</title></rect>'
            )
            if failed:
                out.append(
                    f'<text class="fail" x="{x + bar_w / 2:.1f}" y="{y - 4:.1f}" '
                    f'text-anchor="middle" fill="{FAIL}">✗{failed}<title>{escape(tip)}</title>'
                    "</text>"
                )
        out.append(
            f'<text x="{_LEFT + ci * group_w + group_w / 2:.1f}" y="{_TOP + plot_h + 16}" '
            f'text-anchor="middle" class="tick">{escape(category)}</text>'
        )
    out += _legend([s.name for s in series], PALETTE, _H - 12, width)
    out.append("</svg>")
    return "\n".join(out)


def stacked_bars(
    title: str,
    categories: Sequence[str],
    stacks: Sequence[str],
    parts: Sequence[str],
    values: dict[tuple[str, str, str], float | None],
    unit: str,
) -> str:
    """Per category, one stacked bar per stack (a config), split into ``parts`` (phases).

    ``values[(category, stack, part)]``; the stack's name is written under its bar.
    """
    n = max(1, len(stacks))
    width = max(_W, _LEFT + _RIGHT + len(categories) * (26 * n + 24))
    plot_w, plot_h = width - _LEFT - _RIGHT, _H - _TOP - _BOTTOM
    totals = [sum(values.get((c, s, p)) or 0.0 for p in parts) for c in categories for s in stacks]
    hi = _nice_max(max(totals, default=1.0))
    out = _open(title, width)
    out += _y_axis(_TOP, plot_h, 0.0, hi, unit, width)
    group_w = plot_w / max(1, len(categories))
    bar_w = min(44.0, (group_w - 10) / n)
    for ci, category in enumerate(categories):
        x0 = _LEFT + ci * group_w + (group_w - bar_w * n) / 2
        for si, stack in enumerate(stacks):
            x = x0 + si * bar_w
            base = _TOP + plot_h
            for pi, part in enumerate(parts):
                v = values.get((category, stack, part))
                if not v:
                    continue
                h = v / hi * plot_h
                base -= h
                tip = f"{stack} · {category} · {part}: {_fmt(v)} {unit}"
                out.append(
                    f'<rect class="bar" x="{x + 1:.1f}" y="{base:.1f}" width="{bar_w - 2:.1f}" '
                    f'height="{h:.1f}" fill="{PALETTE[pi % len(PALETTE)]}">'
                    f"<title>{escape(tip)}</title></rect>"
                )
            if n > 1:
                out.append(
                    f'<text x="{x + bar_w / 2:.1f}" y="{_TOP + plot_h + 12}" text-anchor="middle" '
                    f'class="small">{escape(stack[:8])}</text>'
                )
        out.append(
            f'<text x="{_LEFT + ci * group_w + group_w / 2:.1f}" y="{_TOP + plot_h + 26}" '
            f'text-anchor="middle" class="tick">{escape(category)}</text>'
        )
    out += _legend(parts, PALETTE, _H - 12, width)
    out.append("</svg>")
    return "\n".join(out)


@dataclass
class Point:
    x: float
    y: float
    kind: str  # "feasible", "infeasible", "pruned", "best"
    tip: str


def history_chart(
    title: str, points: Sequence[Point], best_line: Sequence[tuple[float, float]], unit: str
) -> str:
    """Every trial's value by trial number, coloured by its state, with the best so far."""
    plot_w, plot_h = _W - _LEFT - _RIGHT, _H - _TOP - _BOTTOM
    xs = [p.x for p in points] or [0.0]
    ys = [p.y for p in points if math.isfinite(p.y)] or [1.0]
    x_lo, x_hi = min(xs), max(max(xs), min(xs) + 1)
    y_lo = 0.0
    y_hi = _nice_max(max(ys))
    out = _open(title)
    out += _y_axis(_TOP, plot_h, y_lo, y_hi, unit, _W)

    def sx(x: float) -> float:
        return _LEFT + (x - x_lo) / (x_hi - x_lo) * plot_w

    def sy(y: float) -> float:
        return _TOP + plot_h - (min(y, y_hi) - y_lo) / (y_hi - y_lo) * plot_h

    colours = {"feasible": PALETTE[0], "best": PALETTE[2], "pruned": MUTED, "infeasible": FAIL}
    if best_line:
        path = " ".join(
            f"{'M' if i == 0 else 'L'}{sx(x):.1f},{sy(y):.1f}" for i, (x, y) in enumerate(best_line)
        )
        out.append(
            f'<path class="line" d="{path}" fill="none" stroke="{PALETTE[2]}" stroke-width="2"/>'
        )
    for p in points:
        if not math.isfinite(p.y):
            continue
        colour = colours.get(p.kind, PALETTE[0])
        if p.kind == "infeasible":
            cx, cy = sx(p.x), sy(p.y)
            out.append(
                f'<path class="point infeasible" d="M{cx - 4:.1f},{cy - 4:.1f}L{cx + 4:.1f},'
                f'{cy + 4:.1f}M{cx - 4:.1f},{cy + 4:.1f}L{cx + 4:.1f},{cy - 4:.1f}" '
                f'stroke="{colour}" stroke-width="2"><title>{escape(p.tip)}</title></path>'
            )
        else:
            out.append(
                f'<circle class="point {p.kind}" cx="{sx(p.x):.1f}" cy="{sy(p.y):.1f}" r="4" '
                f'fill="{colour}"><title>{escape(p.tip)}</title></circle>'
            )
    for t in _ticks(x_lo, x_hi, min(5, int(x_hi - x_lo) or 1)):
        out.append(
            f'<text x="{sx(t):.1f}" y="{_TOP + plot_h + 16}" text-anchor="middle" '
            f'class="tick">{t:.0f}</text>'
        )
    out.append(
        f'<text x="{_LEFT + plot_w / 2}" y="{_TOP + plot_h + 32}" text-anchor="middle" '
        'class="unit">trial</text>'
    )
    names = ["feasible", "best so far", "infeasible (✗)", "pruned"]
    out += _legend(names, [colours["feasible"], colours["best"], FAIL, MUTED], _H - 12)
    out.append("</svg>")
    return "\n".join(out)


def hbar_chart(title: str, items: Sequence[tuple[str, float]], unit: str) -> str:
    """Horizontal bars, largest first: parameter importances."""
    row = 22
    height = _TOP + 16 + row * max(1, len(items))
    label_w = 10 + 7 * max((len(name) for name, _ in items), default=4)
    width = _W
    plot_w = width - label_w - _RIGHT - 50
    hi = max((v for _, v in items), default=1.0) or 1.0
    out = _open(title, width, height)
    for i, (name, v) in enumerate(items):
        y = _TOP + 8 + i * row
        w = max(0.5, v / hi * plot_w)
        out.append(
            f'<text x="{label_w - 6}" y="{y + 14}" text-anchor="end" class="tick">'
            f"{escape(name)}</text>"
        )
        out.append(
            f'<rect class="bar" x="{label_w}" y="{y + 2}" width="{w:.1f}" height="{row - 6}" '
            f'fill="{PALETTE[0]}"><title>{escape(f"{name}: {v:.3f} {unit}")}</title></rect>'
        )
        out.append(f'<text x="{label_w + w + 4:.1f}" y="{y + 14}" class="tick">{v:.2f}</text>')
    out.append("</svg>")
    return "\n".join(out)
