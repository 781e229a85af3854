"""Human-readable results: the markdown table and the learning-curve SVG."""

from __future__ import annotations

import html
from dataclasses import dataclass
from typing import Sequence

from .records import FigureRecord

# Sec. 6.3.8, the thesis's own Alphabet of Movement, for comparison only: its
# start pose, link lengths and board distance were never published, so these
# strings cannot be replayed faithfully on our geometry.
THESIS_STRINGS = {
    "circle": "660600607070777771371116616612",
    "semicircle": "66060060707077",
    "quartercircle": "6606006",
    "hline": "0256000222747",
    "vline": "55575777",
    "sline": "5565555757",
    "bsline": "5156151717717",
}


def _ratio(steps, optimal) -> str:
    if not optimal:
        return "n/a"
    return f"{steps / optimal:.2f}"


def _given(value, missing: str, shown: str = "{:.2f}") -> str:
    """A metric a record may not have (a text has no grid limit and no A* optimum): ``missing`` then,
    never a made-up 0.00 or None."""
    return missing if value is None else shown.format(value)


def _metric(drawing: dict | None, key: str, percent: bool = False) -> str:
    value = (drawing or {}).get(key)
    if value is None:
        return "n/a"
    return f"{value * 100:.0f} %" if percent else f"{value:.2f}"


def _shown(actions: str, limit: int = 40) -> str:
    if not actions:
        return "`-`"
    return f"`{actions}`" if len(actions) <= limit else f"`{actions[:limit]}`... ({len(actions)})"


def markdown_table(records: Sequence[dict]) -> str:
    """Per figure: done, the chalk against the ideal figure, the vertices against the grid, the steps
    against the optimum, what learning cost, and the action strings (ours, then the thesis's)."""
    lines = [
        "| figure | complete | chalk to figure max / mean | figure to chalk max | in contact | deepest | "
        "max vertex error | max grid limit | steps | optimum | steps/optimum | train steps | seconds | "
        "action string | thesis string |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for record in map(FigureRecord, records):
        m, name = record.metrics, record.name
        drawing = m.get("drawing")
        segments = len(record.data.get("segments") or [])
        reused = m.get("reused_segments") or 0
        train = f"{m.get('train_steps', 0):,}" + (f" ({reused} of {segments} reused)" if reused else "")
        lines.append(
            f"| {name} | {'yes' if m.get('complete') else '**no**'} | "
            f"{_metric(drawing, 'path_to_figure_max')} / {_metric(drawing, 'path_to_figure_mean')} | "
            f"{_metric(drawing, 'figure_to_path_max')} | {_metric(drawing, 'contact_share', True)} | "
            f"{_metric(drawing, 'deepest')} | "
            f"{m['max_vertex_error']:.2f} | {_given(m.get('max_grid_limit'), 'n/a')} | "
            f"{m['steps']} | {_given(m.get('optimal_steps'), 'n/a', '{}')} | "
            f"{_ratio(m['steps'], m.get('optimal_steps'))} | {train} | "
            f"{m.get('seconds', 0):.3f} | {_shown(record.actions)} | `{THESIS_STRINGS.get(name, '-')}` |"
        )
    return "\n".join(lines) + "\n" + played_table(records)


def _as_played(value, shown: str = "{:.3f}") -> str:
    return "n/a" if value is None else shown.format(value)


def played_table(records: Sequence[dict]) -> str:
    """Per figure baked with the smooth motion (``metrics.played``): what Blender plays, beside the
    learned path above (the table is left out when no figure has it)."""
    played = [(record.name, record.metrics["played"]) for record in map(FigureRecord, records)
              if isinstance(record.metrics.get("played"), dict)]
    if not played:
        return ""
    lines = ["", "As played (the smooth motion, one sample a frame; the learned strings above are unchanged):", "",
             "| figure | zigzag | stutter | tip within 1 mm | keys / s / channel | chalk to strokes | "
             "strokes to chalk | two-thirds slope (R²) | contact |",
             "|---|---|---|---|---|---|---|---|---|"]
    for name, p in played:
        within = _as_played(p.get("within_1mm"), "{:.1%}")
        contact = "kept" if p.get("contact_kept") else f"**lost** on {len(p.get('contact_lost') or [])} stretch(es)"
        cells = [_as_played(p.get("zigzag")), _as_played(p.get("stutter")), within,
                 _as_played(p.get("keys_per_second"), "{:.1f}"), _as_played(p.get("chalk_to_strokes"), "{:.2f}"),
                 _as_played(p.get("strokes_to_chalk"), "{:.2f}"),
                 f"{_as_played(p.get('power_law_slope'), '{:.2f}')} ({_as_played(p.get('power_law_r2'), '{:.2f}')})",
                 contact]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def plain_table(records: Sequence[dict], actions_shown: int = 40) -> str:
    """The terminal's table: done, vertex error against the grid limit, the chalk, steps, and the
    start of the action string (the whole string is in the JSON)."""
    rows = [("figure", "done", "max err", "limit", "chalk", "contact", "steps", "optimum", "actions")]
    for record in map(FigureRecord, records):
        m = record.metrics
        drawing = m.get("drawing")
        errors = [(drawing or {}).get(k) for k in ("path_to_figure_max", "figure_to_path_max")]
        chalk = f"{max(errors):.2f}" if drawing and None not in errors else "-"
        actions = record.actions or "-"
        if len(actions) > actions_shown:
            actions = f"{actions[:actions_shown]}... ({len(actions)})"
        rows.append((record.name, "yes" if m.get("complete") else "NO",
                     f"{m['max_vertex_error']:.2f}", _given(m.get("max_grid_limit"), "-"), chalk,
                     _metric(drawing, "contact_share", True) if drawing else "-",
                     str(m["steps"]), _given(m.get("optimal_steps"), "-", "{}"), actions))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]) - 1)]
    return "\n".join("  ".join(c.ljust(w) for c, w in zip(r, widths)) + "  " + r[-1] for r in rows) + "\n"


@dataclass
class Curves:
    """One figure's learning curves: per episode, over its segments in order."""

    name: str
    returns: list
    steps: list
    segment_starts: list  # the episode index where each segment's learning begins
    reused: int = 0  # segments taken from an earlier figure (their episodes are that figure's)


def figure_curves(results) -> list[Curves]:
    """The learning curves of each learned figure."""
    curves = []
    for result in results:
        returns, steps, starts = [], [], []
        for segment in result.segments:
            starts.append(len(returns))
            returns.extend(segment.episode_returns)
            steps.extend(segment.episode_steps)
        curves.append(Curves(result.figure.name, returns, steps, starts, int(getattr(result, "reused", 0))))
    return curves


def _number(value: float) -> str:
    return f"{value:,.0f}" if abs(value) >= 10 else f"{value:.2g}"


def learning_curves_svg(curves: Sequence[Curves], width: int = 960) -> str:
    """Per figure, the return and the steps of every episode, side by side, with axes.

    The segments' episodes are laid end to end (sec. 6.2 learns one segment
    after another), so each segment's start is marked by a tick under the
    plot; the y axis gives the range, outside the plot.
    """
    pad, axis_w, title_h, plot_h, axis_h = 14, 64, 20, 110, 30
    panel_w = (width - 3 * pad - 2 * axis_w) // 2
    row_h = title_h + plot_h + axis_h + pad
    height = pad + len(curves) * row_h
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
           f'viewBox="0 0 {width} {height}" font-family="sans-serif" font-size="11">',
           f'<rect width="{width}" height="{height}" fill="white"/>']
    for row, curve in enumerate(curves):
        top = pad + row * row_h
        note = f", {curve.reused} of {len(curve.segment_starts)} segments reused from an earlier figure" \
            if curve.reused else ""
        out.append(f'<text x="{pad}" y="{top + 14}" font-weight="bold">{html.escape(curve.name)}'
                   f'<tspan font-weight="normal">&#160;({len(curve.segment_starts)} segments, '
                   f'{len(curve.returns):,} episodes{html.escape(note)})</tspan></text>')
        for column, (series, label, colour) in enumerate(((curve.returns, "return per episode", "#1f77b4"),
                                                           (curve.steps, "steps per episode", "#d62728"))):
            x0 = pad + axis_w + column * (panel_w + pad + axis_w)
            y0 = top + title_h
            out.append(f'<rect x="{x0}" y="{y0}" width="{panel_w}" height="{plot_h}" fill="none" stroke="#bbb"/>')
            out.append(f'<text x="{x0 + panel_w / 2}" y="{y0 + plot_h + 26}" text-anchor="middle" fill="#444">'
                       f'{label}; episodes of the segments in order (ticks: segment starts)</text>')
            if not series:
                out.append(f'<text x="{x0 + 8}" y="{y0 + 20}" fill="#888">no episodes (planned, or reused)</text>')
                continue
            lo, hi = min(series), max(series)
            span = (hi - lo) or 1.0
            out.append(f'<text x="{x0 - 4}" y="{y0 + 10}" text-anchor="end" fill="{colour}">{_number(hi)}</text>')
            out.append(f'<text x="{x0 - 4}" y="{y0 + plot_h}" text-anchor="end" fill="{colour}">{_number(lo)}</text>')
            count = max(len(series) - 1, 1)
            for start in curve.segment_starts:
                tx = x0 + panel_w * start / count
                out.append(f'<line x1="{tx:.1f}" y1="{y0 + plot_h}" x2="{tx:.1f}" y2="{y0 + plot_h + 6}" '
                           f'stroke="#999" stroke-width="0.6"/>')
            stride = max(1, len(series) // (2 * panel_w))
            points = []
            for i in range(0, len(series), stride):
                px = x0 + panel_w * i / count
                py = y0 + plot_h - 2 - (plot_h - 4) * (series[i] - lo) / span
                points.append(f"{px:.1f},{py:.1f}")
            out.append(f'<polyline fill="none" stroke="{colour}" stroke-width="0.8" points="{" ".join(points)}"/>')
    out.append("</svg>")
    return "\n".join(out) + "\n"
