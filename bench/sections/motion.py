"""9. Motion that reads as human (issue 23), measured on what Blender plays (bench/motion_bpy.py, in its
own process): HUMAN timing against the constant speed."""

from __future__ import annotations

from harness import run_bpy_script, status


def run(cfg: dict, shared: dict) -> dict:
    """Issue 23's measures on what Blender plays, HUMAN timing against the constant speed."""
    base = {"title": "Motion that reads as human",
            "target": ("pen-down exponent in [-0.38, -0.28] with R2 >= 0.6 (goal 0.8) on HELLO WORLD and the "
                       "circle; pen-up R2 >= 0.9 against minimum jerk; max speed <= 3 x mean; chalk within 0.05 "
                       "of the constant speed's; duration within 20 %")}
    measured = run_bpy_script("motion_bpy.py", [cfg["motion_cases"]], 900)
    if "status" in measured:
        return {**base, **measured}
    ok = True
    for name, m in measured.items():
        ok &= m["max_over_mean_speed"] <= 3.0 and abs(m["seconds"] / m["seconds_constant"] - 1) <= 0.2
        ok &= m["chalk_gap_max"] <= 0.05 and m["contact_share_change_max"] <= 0.05
        if name in ("circle", "HELLO WORLD", "HI"):
            ok &= -0.38 <= m["exponent"] <= -0.28 and m["r2"] >= 0.6
        if m["pen_up_moves"]:
            ok &= m["pen_up_r2_min"] >= 0.9
    return {**base, "cases": measured, "status": status(bool(ok))}


def markdown(m: dict) -> list:
    lines = [f"## {m['title']}", "", f"Target: {m['target']}. Status: **{m['status']}**", ""]
    if "cases" not in m:
        return lines + [f"({m.get('reason', '')})", ""]
    lines += ["| case | exponent (R²) | exponent, curvature >= 0.02 (R²) | pen-up R² min / median (moves) | "
              "max / mean speed | keys / s / joint: human linear, human Bezier, constant; the staircase | "
              "duration human / constant | chalk metrics' largest change against the constant speed; against the "
              "staircase; contact share's |", "|---|---|---|---|---|---|---|---|"]
    for name, c in m["cases"].items():
        up = (f"{c['pen_up_r2_min']:.3f} / {c['pen_up_r2_median']:.3f} ({c['pen_up_moves']})"
              if c["pen_up_moves"] else "-")
        gap = f"{c['chalk_gap_max']:.3f}"
        lines.append(f"| {name} | {c['exponent']:.3f} ({c['r2']:.3f}) | {c['exponent_curved']:.3f} ({c['r2_curved']:.3f}) "
                     f"| {up} | {c['max_over_mean_speed']:.2f} | {c['keys_per_second_per_joint']:.1f}, "
                     f"{c['keys_per_second_per_joint_bezier']:.1f}, {c['keys_per_second_per_joint_constant']:.1f}; "
                     f"{c['keys_per_second_per_joint_staircase']:.1f} "
                     f"| {c['seconds']:.2f} / {c['seconds_constant']:.2f} s | {gap}; {c['chalk_gap_staircase_max']:.3f}; "
                     f"{c['contact_share_change_max']:.3f} |")
    return lines + [""]
