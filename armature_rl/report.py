"""Human-readable results: the markdown table and the learning-curve SVG."""

from __future__ import annotations

import html
from typing import Sequence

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


def markdown_table(records: Sequence[dict]) -> str:
    lines = [
        "| figure | complete | action string | max error | mean error | max grid limit | steps | optimum | steps/optimum | train steps | seconds | thesis string |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for record in records:
        m = record["metrics"]
        name = record["figure"]["name"]
        lines.append(
            f"| {name} | {'yes' if m.get('complete') else '**no**'} | `{record['actions'] or '-'}` | "
            f"{m['max_vertex_error']:.2f} | {m['mean_vertex_error']:.2f} | {m.get('max_grid_limit', 0):.2f} | "
            f"{m['steps']} | {m.get('optimal_steps') if m.get('optimal_steps') is not None else 'n/a'} | "
            f"{_ratio(m['steps'], m.get('optimal_steps'))} | {m.get('train_steps', 0)} | "
            f"{m.get('seconds', 0):.3f} | `{THESIS_STRINGS.get(name, '-')}` |"
        )
    return "\n".join(lines) + "\n"


def plain_table(records: Sequence[dict]) -> str:
    rows = [("figure", "done", "max err", "limit", "steps", "optimum", "actions")]
    for record in records:
        m = record["metrics"]
        rows.append((record["figure"]["name"], "yes" if m.get("complete") else "NO",
                     f"{m['max_vertex_error']:.2f}", f"{m.get('max_grid_limit', 0):.2f}",
                     str(m["steps"]), str(m.get("optimal_steps")), record["actions"] or "-"))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]) - 1)]
    return "\n".join("  ".join(c.ljust(w) for c, w in zip(r, widths)) + "  " + r[-1] for r in rows) + "\n"


def learning_curves_svg(curves: Sequence[tuple[str, list, list]], width: int = 900) -> str:
    """Per figure, return per episode and steps per episode (segments in a row).

    ``curves`` holds (figure name, returns, steps) with one value per episode
    over all of the figure's segments in order.
    """
    panel_h, pad, label_w = 90, 12, 110
    height = pad + len(curves) * (2 * panel_h + pad) + pad
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
           f'viewBox="0 0 {width} {height}" font-family="sans-serif" font-size="11">',
           f'<rect width="{width}" height="{height}" fill="white"/>']
    plot_w = width - label_w - 2 * pad
    y = pad
    for name, returns, steps in curves:
        for series, label, colour in ((returns, "return", "#1f77b4"), (steps, "steps", "#d62728")):
            out.append(f'<text x="{pad}" y="{y + 14}">{html.escape(name)}</text>')
            out.append(f'<text x="{pad}" y="{y + 30}" fill="{colour}">{label} / episode</text>')
            x0 = label_w + pad
            out.append(f'<rect x="{x0}" y="{y}" width="{plot_w}" height="{panel_h - 8}" fill="none" stroke="#ccc"/>')
            if series:
                lo, hi = min(series), max(series)
                span = (hi - lo) or 1.0
                stride = max(1, len(series) // plot_w)
                points = []
                for i in range(0, len(series), stride):
                    px = x0 + plot_w * i / max(len(series) - 1, 1)
                    py = y + (panel_h - 10) - (panel_h - 12) * (series[i] - lo) / span
                    points.append(f"{px:.1f},{py:.1f}")
                out.append(f'<polyline fill="none" stroke="{colour}" stroke-width="1" points="{" ".join(points)}"/>')
                out.append(f'<text x="{x0 + plot_w - 4}" y="{y + 12}" text-anchor="end" fill="#666">max {hi:.0f}</text>')
                out.append(f'<text x="{x0 + plot_w - 4}" y="{y + panel_h - 12}" text-anchor="end" fill="#666">min {lo:.0f}</text>')
            y += panel_h
        y += pad
    out.append("</svg>")
    return "\n".join(out) + "\n"


def figure_curves(results) -> list[tuple[str, list, list]]:
    """(name, returns, steps) per learned figure, its segments' episodes in order."""
    curves = []
    for result in results:
        returns, steps = [], []
        for segment in result.segments:
            returns.extend(segment.episode_returns)
            steps.extend(segment.episode_steps)
        curves.append((result.figure.name, returns, steps))
    return curves
