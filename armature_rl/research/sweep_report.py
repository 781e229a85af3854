"""A sweep's summary: per rig, figure and preset, the completion rate with its 95 % Wilson interval,
the median steps over the optimum and the thesis's own string length beside ours; as markdown, as an
SVG plot and as JSON (``summary.md``, ``summary.svg``, ``summary.json`` in the sweep's folder)."""

from __future__ import annotations

import html
import json
import math
import statistics
from pathlib import Path
from typing import Sequence

from ..files.report import THESIS_STRINGS

Z95 = 1.959963984540054  # the standard normal's 97.5th percentile
PRESET_COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b")


def wilson_interval(successes: int, runs: int, z: float = Z95) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion: unlike the normal approximation it stays in
    [0, 1] and is not empty at 0 of n or n of n, the rates a sweep of 20 seeds meets most."""
    if runs == 0:
        return (0.0, 1.0)
    p = successes / runs
    centre = (p + z * z / (2 * runs)) / (1 + z * z / runs)
    half = z * math.sqrt(p * (1 - p) / runs + z * z / (4 * runs * runs)) / (1 + z * z / runs)
    return (max(0.0, centre - half), min(1.0, centre + half))


def _median(values: Sequence) -> float | None:
    values = [v for v in values if v is not None]
    return statistics.median(values) if values else None


def summarise(specs: Sequence, rows: Sequence[dict]) -> list[dict]:
    """One group per rig, figure and preset of ``specs`` (their order), from each spec's latest line."""
    latest = {(r.get("rig"), r.get("figure"), r.get("preset"), r.get("seed")): r for r in rows}
    groups: dict = {}
    for spec in specs:
        groups.setdefault((spec.rig, spec.figure, spec.preset), []).append(latest.get(spec.key))
    summary = []
    for (rig, figure, preset), found in groups.items():
        ok = [r for r in found if r is not None and r["status"] == "ok"]
        complete = [r for r in ok if r["complete"]]
        low, high = wilson_interval(len(complete), len(ok))
        thesis = THESIS_STRINGS.get(figure)
        summary.append({
            "rig": rig, "figure": figure, "preset": preset, "runs": len(ok), "complete": len(complete),
            "failed": sum(r is not None and r["status"] == "failed" for r in found),
            "errors": sum(r is not None and r["status"] == "error" for r in found),
            "missing": sum(r is None for r in found),
            "rate": len(complete) / len(ok) if ok else None, "ci_low": low, "ci_high": high,
            "thesis_steps": len(thesis) if thesis else None,
            "median_steps_complete": _median([r["steps"] for r in complete]),
            "median_steps": _median([r["steps"] for r in ok]),  # an unreached walk is cut at its closest
            "median_steps_over_optimum": _median([r["steps_over_optimum"] for r in complete]),
            "median_max_vertex_error": _median([r["max_vertex_error"] for r in ok]),
            "median_chalk_to_figure_max": _median([(r["chalk"] or {}).get("path_to_figure_max") for r in ok]),
            "median_contact_share": _median([(r["chalk"] or {}).get("contact_share") for r in ok]),
            "median_seconds": _median([r["seconds"] for r in ok]),
            "median_peak_memory_mib": _median([r["peak_memory_mib"] for r in ok]),
        })
    return summary


def _shown(value, form: str = "{:.2f}") -> str:
    return "-" if value is None else form.format(value)


def summary_markdown(groups: Sequence[dict], timing: dict) -> str:
    lines = ["| rig | figure | preset | runs | complete | rate [95 % CI] | median steps: complete / all | "
             "thesis string | median steps / optimum | median max vertex error | median chalk to figure max | "
             "median contact | median seconds | median peak MiB |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for g in groups:
        rate = "-" if g["rate"] is None else f"{g['rate']:.0%} [{g['ci_low']:.0%}, {g['ci_high']:.0%}]"
        lost = "".join(f", {g[k]} {k}" for k in ("failed", "errors", "missing") if g[k])
        lines.append(f"| {g['rig']} | {g['figure']} | {g['preset']} | {g['runs']}{lost} | {g['complete']} | {rate} | "
                     f"{_shown(g['median_steps_complete'], '{:g}')} / {_shown(g['median_steps'], '{:g}')} | "
                     f"{_shown(g['thesis_steps'], '{:d}')} | "
                     f"{_shown(g['median_steps_over_optimum'])} | {_shown(g['median_max_vertex_error'])} | "
                     f"{_shown(g['median_chalk_to_figure_max'])} | {_shown(g['median_contact_share'], '{:.0%}')} | "
                     f"{_shown(g['median_seconds'])} | {_shown(g['median_peak_memory_mib'], '{:.0f}')} |")
    lines.append("")
    lines.append(f"This invocation ran {timing['runs']} runs on {timing['workers']} worker(s) in "
                 f"{timing['wall_seconds']:.1f} s: {timing['learning_seconds']:.1f} s of learning "
                 f"({timing['run_seconds']:.1f} s of whole runs, setup and scoring included).")
    return "\n".join(lines) + "\n"


def summary_svg(groups: Sequence[dict], width: int = 720) -> str:
    """Per figure, a bar per preset: the completion rate, its 95 % interval as a whisker."""
    presets = list(dict.fromkeys(g["preset"] for g in groups))
    colours = {p: PRESET_COLOURS[i % len(PRESET_COLOURS)] for i, p in enumerate(presets)}
    left, pad, bar, gap = 170, 12, 12, 10
    plot_w = width - left - 2 * pad
    blocks = list(dict.fromkeys((g["rig"], g["figure"]) for g in groups))
    height = pad * 3 + 24 + len(blocks) * (len(presets) * (bar + 2) + gap) + 20
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
           f'viewBox="0 0 {width} {height}" font-family="sans-serif" font-size="11">',
           f'<rect width="{width}" height="{height}" fill="white"/>',
           f'<text x="{pad}" y="{pad + 10}" font-weight="bold">completion rate per figure and preset, '
           f'95 % Wilson interval</text>']
    for i, preset in enumerate(presets):
        out.append(f'<rect x="{left + i * 110}" y="{pad + 18}" width="10" height="10" fill="{colours[preset]}"/>'
                   f'<text x="{left + i * 110 + 14}" y="{pad + 27}">{html.escape(preset)}</text>')
    top = pad * 2 + 24
    for rig, figure in blocks:
        out.append(f'<text x="{pad}" y="{top + bar}">{html.escape(f"{rig} {figure}")}</text>')
        for g in (g for g in groups if (g["rig"], g["figure"]) == (rig, figure)):
            y = top + presets.index(g["preset"]) * (bar + 2)
            out.append(f'<rect x="{left}" y="{y}" width="{plot_w}" height="{bar}" fill="#f2f2f2"/>')
            if g["rate"] is not None:
                out.append(f'<rect x="{left}" y="{y}" width="{plot_w * g["rate"]:.1f}" height="{bar}" '
                           f'fill="{colours[g["preset"]]}"/>')
                x0, x1 = left + plot_w * g["ci_low"], left + plot_w * g["ci_high"]
                mid = y + bar / 2
                out.append(f'<path d="M{x0:.1f},{mid}H{x1:.1f}M{x0:.1f},{y + 2}V{y + bar - 2}M{x1:.1f},{y + 2}'
                           f'V{y + bar - 2}" stroke="black" stroke-width="1.2" fill="none"/>')
        top += len(presets) * (bar + 2) + gap
    for tick in range(0, 101, 25):
        x = left + plot_w * tick / 100
        out.append(f'<text x="{x:.1f}" y="{top + 12}" text-anchor="middle" fill="#444">{tick} %</text>')
    out.append("</svg>")
    return "\n".join(out) + "\n"


def write_summary(out: Path, specs: Sequence, rows: Sequence[dict], timing: dict) -> dict:
    """summary.md, summary.svg and summary.json in ``out``; returns the JSON's content."""
    groups = summarise(specs, rows)
    markdown = out / "summary.md"
    markdown.write_text(summary_markdown(groups, timing), encoding="utf-8")
    (out / "summary.svg").write_text(summary_svg(groups), encoding="utf-8")
    summary = {"groups": groups, "timing": timing, "markdown_path": str(markdown)}
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n", encoding="utf-8")
    return summary
