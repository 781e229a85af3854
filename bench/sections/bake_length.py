"""The extension's own bake (keys and chalk, bench/bake_extension.py) of a short and a long animation:
is it linear in the animation's length?  A row of the summary table (numbered 7 there), no part of its own."""

from __future__ import annotations

from harness import ERROR, SKIPPED, run_bpy_script, status


def run(cfg: dict, shared: dict) -> dict:
    """The extension's bake (keys and chalk) of 4,000 and 24,000 frames: linear means about 6 times."""
    base = {"title": "The extension's bake against the animation's length",
            "target": "24,000 frames take about 6 x the time of 4,000 (linear)"}
    measured = run_bpy_script("bake_extension.py", cfg["bake_lengths"], 300)
    if "status" in measured:
        return {**base, **measured}
    # Linear, with room for the strokes: a longer random walk leaves the board more often.
    return {**base, **measured, "status": status(measured["ratio"] <= 1.5 * measured["length_ratio"])}


def summary(bl: dict) -> list:
    if bl["status"] in (SKIPPED, ERROR):
        return [f"| 7. The extension's bake against its length | {bl['status']}: {bl['reason'][:80]} | linear "
                f"| {bl['status']} |"]
    short, long = bl["bakes"][0], bl["bakes"][-1]
    return [f"| 7. The extension's bake, {long['frames']:,} against {short['frames']:,} frames | "
            f"{long['seconds_median']:.3f} s / {short['seconds_median']:.3f} s = {bl['ratio']:.1f} x "
            f"(length {bl['length_ratio']:.1f} x; {long['strokes']} and {short['strokes']} strokes) | "
            f"about {bl['length_ratio']:.0f} x (linear) | {bl['status']} |"]


def markdown(bl: dict) -> list:
    return []
