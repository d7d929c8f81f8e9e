"""Line charts as inline SVG, drawn from the numbers they are given (no plotting library).

The chart maps data to a fixed ``VIEW_WIDTH`` x ``VIEW_HEIGHT`` view box (the
page scales it to its column): ``x_view = left + (x - x_min) / (x_max - x_min)
* plot_width``, ``y_view = top + (y_max - y) / (y_max - y_min) * plot_height``
(up is larger).  Every point is a ``<circle>`` carrying ``data-series``,
``data-x`` and ``data-value`` (the value itself, ``repr`` of the float) and a
``<title>`` tooltip, so a reader can hover and a test can read it back.
Points that are not finite (PSNR of identical images) are left out and listed
in the chart's note.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from .page import esc

VIEW_WIDTH, VIEW_HEIGHT = 640, 280
MARGIN_LEFT, MARGIN_RIGHT, MARGIN_TOP, MARGIN_BOTTOM = 76, 14, 12, 42
#: Colour classes (page.css) cycled over the series.
COLOUR_CLASSES = 8


@dataclass
class Series:
    """One line: ``points`` are (x, y, tooltip); ``colour`` indexes the palette; ``dashed`` for reference data."""

    name: str
    points: list[tuple[float, float | None, str]]
    colour: int
    dashed: bool = False
    key: str = ""
    skipped: list[str] = field(default_factory=list)


def nice_ticks(low: float, high: float, count: int = 5) -> list[float]:
    """About ``count`` round tick values (1, 2 or 5 times a power of ten apart) covering [low, high]."""
    if not (math.isfinite(low) and math.isfinite(high)):
        return []
    if high <= low:
        high = low + (abs(low) * 0.01 or 1.0)
    raw = (high - low) / max(count - 1, 1)
    power = 10 ** math.floor(math.log10(raw))
    step = next(multiple * power for multiple in (1, 2, 2.5, 5, 10) if multiple * power >= raw)
    first = math.floor(low / step) * step
    ticks = []
    value = first
    while value <= high + step * 1e-9:
        ticks.append(round(value, 12))
        value += step
    if ticks[-1] < high - step * 1e-9:
        ticks.append(round(value, 12))
    return ticks


def _tick_text(value: float, step: float) -> str:
    decimals = max(0, -math.floor(math.log10(step))) if step > 0 else 0
    if step > 0 and round(step, decimals) != step:
        decimals += 1
    return f"{value:.{decimals}f}"


def line_chart(series: list[Series], chart_id: str, title: str, x_label: str, y_label: str,
               x_ticks: list[tuple[float, str]]) -> str:
    """The chart's ``<figure>``: the SVG, an HTML legend (it wraps on narrow screens) and a note on left-out points."""
    finite = [y for line in series for _, y, _ in line.points if y is not None and math.isfinite(y)]
    xs = [x for x, _ in x_ticks] + [x for line in series for x, _, _ in line.points]
    if not finite or not xs:
        return f'<figure class="chart" id="{esc(chart_id)}"><figcaption>{esc(title)}: no finite values to draw.</figcaption></figure>'
    ticks = nice_ticks(min(finite), max(finite))
    y_min, y_max = ticks[0], ticks[-1]
    if y_max <= y_min:
        y_max = y_min + 1.0
    x_min, x_max = min(xs), max(xs)
    if x_max <= x_min:
        x_min, x_max = x_min - 0.5, x_max + 0.5
    plot_w = VIEW_WIDTH - MARGIN_LEFT - MARGIN_RIGHT
    plot_h = VIEW_HEIGHT - MARGIN_TOP - MARGIN_BOTTOM

    def to_x(x: float) -> float:
        return MARGIN_LEFT + (x - x_min) / (x_max - x_min) * plot_w

    def to_y(y: float) -> float:
        return MARGIN_TOP + (y_max - y) / (y_max - y_min) * plot_h

    parts = [f'<svg class="chart-svg" viewBox="0 0 {VIEW_WIDTH} {VIEW_HEIGHT}" role="img" '
             f'aria-labelledby="{esc(chart_id)}-title" preserveAspectRatio="xMidYMid meet">',
             f'<title id="{esc(chart_id)}-title">{esc(title)}</title>']
    step = ticks[1] - ticks[0] if len(ticks) > 1 else 1.0
    for value in ticks:
        y = to_y(value)
        parts.append(f'<line class="grid" x1="{MARGIN_LEFT}" x2="{VIEW_WIDTH - MARGIN_RIGHT}" y1="{y:.2f}" y2="{y:.2f}"/>')
        parts.append(f'<text class="tick" x="{MARGIN_LEFT - 6}" y="{y + 4:.2f}" text-anchor="end">'
                     f'{esc(_tick_text(value, step))}</text>')
    for x, label in x_ticks:
        parts.append(f'<text class="tick" x="{to_x(x):.2f}" y="{VIEW_HEIGHT - MARGIN_BOTTOM + 16}" '
                     f'text-anchor="middle">{esc(label)}</text>')
    parts.append(f'<text class="axis-label" x="{MARGIN_LEFT + plot_w / 2:.1f}" y="{VIEW_HEIGHT - 6}" '
                 f'text-anchor="middle">{esc(x_label)}</text>')
    parts.append(f'<text class="axis-label" transform="translate(14 {MARGIN_TOP + plot_h / 2:.1f}) rotate(-90)" '
                 f'text-anchor="middle">{esc(y_label)}</text>')
    notes = []
    for line in series:
        css = f"s{line.colour % COLOUR_CLASSES}" + (" dashed" if line.dashed else "")
        key = line.key or line.name
        drawn = [(x, y, tip) for x, y, tip in line.points if y is not None and math.isfinite(y)]
        left_out = [tip for x, y, tip in line.points if y is None or not math.isfinite(y)]
        if left_out:
            notes.append(f"{line.name}: {len(left_out)} point{'s' if len(left_out) > 1 else ''} not finite, not drawn "
                         f"({'; '.join(left_out[:3])}{'; ...' if len(left_out) > 3 else ''})")
        if len(drawn) > 1:
            path = " ".join(f"{to_x(x):.2f},{to_y(y):.2f}" for x, y, _ in drawn)
            parts.append(f'<polyline class="line {css}" data-series="{esc(key)}" points="{path}"/>')
        for x, y, tip in drawn:
            parts.append(f'<circle class="point {css}" data-series="{esc(key)}" data-x="{x!r}" data-value="{y!r}" '
                         f'cx="{to_x(x):.2f}" cy="{to_y(y):.2f}" r="{3.2 if line.dashed else 4}"><title>{esc(tip)}</title>'
                         '</circle>')
    parts.append("</svg>")
    legend = "".join(f'<li><span class="swatch s{line.colour % COLOUR_CLASSES}{" dashed" if line.dashed else ""}">'
                     f'</span>{esc(line.name)}</li>' for line in series)
    note = f'<p class="note">{esc("; ".join(notes))}.</p>' if notes else ""
    return (f'<figure class="chart" id="{esc(chart_id)}">{"".join(parts)}<figcaption>{esc(title)}'
            f'<ul class="legend">{legend}</ul>{note}</figcaption></figure>')
