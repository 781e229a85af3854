"""5. Baking 10,000 keyframes per curve in the bpy module, standalone (bench/bake_bpy.py, in its own
process; SKIPPED where bpy does not import)."""

from __future__ import annotations

from harness import ERROR, SKIPPED, run_bpy_script, status
from settings import TARGETS


def run(cfg: dict, shared: dict) -> dict:
    base = {"title": "Baking keyframes in bpy",
            "target": f"3 F-curves x 10,000 keys <= {TARGETS['bake_seconds_max']:g} s",
            "keys_per_curve": cfg["bake_keys"], "curves": 3}
    measured = run_bpy_script("bake_bpy.py", [cfg["bake_keys"], cfg["bake_repeats"]], 180)
    if "status" in measured:
        return {**base, **measured}
    note = ("scene/keys.py bakes the same way (new_channels, fill); "
            "this benchmark stays standalone and does not import the extension")
    return {**base, **measured, "note": note,
            "status": status(measured["seconds_median"] <= TARGETS["bake_seconds_max"])}


def summary(b: dict) -> list:
    if b["status"] in (SKIPPED, ERROR):
        return [f"| 5. Bake 3 x {b['keys_per_curve']:,} keys | {b['status']}: {b['reason'][:80]} | <= 0.1 s "
                f"| {b['status']} |"]
    return [f"| 5. Bake 3 x {b['keys_per_curve']:,} keys | {b['seconds_median'] * 1000:.1f} ms | "
            f"<= 0.1 s | {b['status']} |"]


def markdown(b: dict) -> list:
    out = ["## 5. Baking keyframes in bpy", ""]
    if b["status"] in (SKIPPED, ERROR):
        out.append(f"**{b['status']}**: {b['reason']}")
    else:
        out += [f"bpy {b['bpy_version']}, {b['api']} API, in a child process with BLENDER_USER_RESOURCES "
                f"in a temporary folder: a new action, 3 F-curves x {b['keys_per_curve']:,} keys with "
                "`keyframe_points.add` + `foreach_set('co')` + `foreach_set('interpolation')` + `update()`, "
                f"assigned to an armature object. Median of {b['repeats']}: "
                f"**{b['seconds_median'] * 1000:.1f} ms** (target <= 100 ms): **{b['status']}**. "
                f"Played back to within {b['playback_max_error']:.1e}. ({b['note']}.)"]
    return out + [""]
