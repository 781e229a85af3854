"""7. Writing 'HELLO WORLD' on two lines, learned and baked in the bpy module (bench/write_word.py, in its
own process): the writing issue's target."""

from __future__ import annotations

from harness import mib, run_bpy_script, status
from settings import TARGETS


def run(cfg: dict, shared: dict) -> dict:
    """'HELLO WORLD' on two lines, learned and baked in the bpy module (the writing issue's target)."""
    base = {"title": "Writing a word",
            "target": (f"'HELLO WORLD' (two lines) learned and baked <= {TARGETS['writing_seconds_max']:g} s (goal 3 s), "
                       f"pen-down path within {TARGETS['fine_path_max']:g} of the strokes (goal 1.0), no chalk "
                       f"while the pen is up, every letter complete")}
    measured = run_bpy_script("write_word.py", [cfg["writing_text"]], 300)
    if "status" in measured:
        return {**base, **measured}
    drawing = measured["drawing"]
    ok = (measured["complete"] and len(measured["lines"]) == 2 and measured["total_seconds"] <= TARGETS["writing_seconds_max"]
          and drawing["path_to_figure_max"] is not None and drawing["path_to_figure_max"] <= TARGETS["fine_path_max"]
          and not drawing["stray_chalk"] and measured["strokes_drawn"] == measured["strokes"])
    return {**base, **measured, "status": status(ok)}


def markdown(w: dict) -> list:
    out = ["## 7. Writing a word", "", f"Target: {w['target']}. Status: **{w['status']}**."]
    if "drawing" not in w:
        return out + ["", f"Not measured: {w.get('reason')}", ""]
    d = w["drawing"]
    out += ["", f"{w['text']!r} on {len(w['lines'])} lines ({' / '.join(w['lines'])}), {w['letters']} letters, "
            f"{w['strokes']} strokes, {w['segments']} segments, {w['actions']} actions, {w['frames']} frames: layout "
            f"and reach check {w['plan_seconds']:.2f} s, learning {w['learn_seconds']:.2f} s, bake with chalk "
            f"{w['bake_seconds']:.2f} s, **{w['total_seconds']:.2f} s** in all; peak RSS {mib(w['peak_rss_bytes'])} "
            f"(the bpy module alone {mib(w['baseline_rss_bytes'])}).", "",
            f"Pen-down path to the strokes: max **{d['path_to_figure_max']:.2f}**, mean {d['path_to_figure_mean']:.2f}; "
            f"strokes to the path: max {d['figure_to_path_max']:.2f}; pen-down contact {100 * d['contact_share']:.1f} %; "
            f"stray chalk with the pen up: **{'yes' if d['stray_chalk'] else 'no'}** (the farthest pen-up touch from a "
            f"stroke {d['stray_distance_max']:.2f}); chalk strokes drawn {w['strokes_drawn']} of {w['strokes']}.", "",
            "| Letter | Path->strokes max / mean | Strokes->path max | Contact |", "|---|---|---|---|"]
    for entry in d["letters"]:
        cells = [entry.get(k) for k in ("path_to_strokes_max", "path_to_strokes_mean", "strokes_to_path_max")]
        shown = ["-" if c is None else f"{c:.2f}" for c in cells]
        out.append(f"| {entry['char']} | {shown[0]} / {shown[1]} | {shown[2]} | {100 * entry['contact_share']:.0f} % |")
    return out + [""]
