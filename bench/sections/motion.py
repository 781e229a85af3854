"""9. Motion that reads as human (issue 23), measured on what Blender plays (bench/motion_bpy.py, in its
own process): HUMAN timing against the constant speed; and issue 34's measures of the default (smooth)
bake beside the learned path's, one sample a frame through Blender's evaluation."""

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
        ok &= _played_ok(name, m["played"])
        if "max_over_mean_speed" not in m:  # a case measured as played only (the metarig)
            continue
        ok &= m["max_over_mean_speed"] <= 3.0 and abs(m["seconds"] / m["seconds_constant"] - 1) <= 0.2
        ok &= m["chalk_gap_max"] <= 0.05 and m["contact_share_change_max"] <= 0.05
        if name in ("circle", "HELLO WORLD", "HI"):
            ok &= -0.38 <= m["exponent"] <= -0.28 and m["r2"] >= 0.6
        if m["pen_up_moves"]:
            ok &= m["pen_up_r2_min"] >= 0.9
    return {**base, "cases": measured, "status": status(bool(ok))}


# Issue 34's targets on what Blender plays with the smooth motion: (measure, worst allowed, which way).
PLAYED_TARGETS = (("zigzag", 1.04, max), ("stutter", 0.05, max), ("within_1mm", 0.95, min),
                  ("keys_per_second", 8.0, max), ("chalk_to_strokes", 0.6, max), ("strokes_to_chalk", 0.6, max))
PLAYED_COLUMNS = ("zigzag", "stutter", "within_1mm", "keys_per_second", "chalk_to_strokes", "strokes_to_chalk",
                  "power_law_slope", "pen_up_touching", "bake_seconds", "frames")


def _rows(played) -> list:
    return played if isinstance(played, list) else [played]


def _worst(rows: list, key: str, pick=max):
    values = [row[key] for row in rows if row.get(key) is not None]
    return pick(values) if values else None


def _played_ok(name: str, played: dict) -> bool:
    """The smooth bake within issue 34's targets (chalk on arm4 only; the slope on HELLO WORLD)."""
    rows = _rows(played["smooth"])
    ok = True
    for key, limit, pick in PLAYED_TARGETS:
        if "chalk" in key and "metarig" in name:  # the chalk targets are arm4's
            continue
        worst = _worst(rows, key, pick)
        ok &= worst is None or (worst <= limit if pick is max else worst >= limit)
    if name == "HELLO WORLD":
        slope = rows[0].get("power_law_slope")
        ok &= slope is not None and -0.38 <= slope <= -0.28
    return bool(ok)


def played_markdown(cases: dict) -> list:
    """Issue 34's table: each case's smooth bake and its learned path, as Blender plays them (the worst
    figure of several)."""
    lines = ["### As played (issue 34): the smooth motion against the learned path", "",
             "Targets: zigzag <= 1.04, stutter <= 0.05, tip within 1 mm >= 95 %, <= 8 keys/s/channel, chalk <-> "
             "strokes <= 0.6 units (arm4), two-thirds slope in [-0.38, -0.28] on HELLO WORLD, no chalk pen up.", "",
             "| case | motion | " + " | ".join(PLAYED_COLUMNS) + " |", "|---|---|" + "---|" * len(PLAYED_COLUMNS)]
    for name, c in cases.items():
        for motion in ("smooth", "learned"):
            rows = _rows(c["played"][motion])
            cells = []
            for key in PLAYED_COLUMNS:
                pick = min if key == "within_1mm" else max
                value = _worst(rows, key, pick)
                cells.append("-" if value is None else f"{value:.3f}" if isinstance(value, float) else str(value))
            lines.append(f"| {name} | {motion} | " + " | ".join(cells) + " |")
    return lines + [""]


def markdown(m: dict) -> list:
    lines = [f"## {m['title']}", "", f"Target: {m['target']}. Status: **{m['status']}**", ""]
    if "cases" not in m:
        return lines + [f"({m.get('reason', '')})", ""]
    lines += ["| case | exponent (R²) | exponent, curvature >= 0.02 (R²) | pen-up R² min / median (moves) | "
              "max / mean speed | keys / s / joint: human linear, human Bezier, constant; the staircase | "
              "duration human / constant | chalk metrics' largest change against the constant speed; against the "
              "staircase; contact share's |", "|---|---|---|---|---|---|---|---|"]
    for name, c in m["cases"].items():
        if "max_over_mean_speed" not in c:
            continue
        up = (f"{c['pen_up_r2_min']:.3f} / {c['pen_up_r2_median']:.3f} ({c['pen_up_moves']})"
              if c["pen_up_moves"] else "-")
        gap = f"{c['chalk_gap_max']:.3f}"
        lines.append(f"| {name} | {c['exponent']:.3f} ({c['r2']:.3f}) | {c['exponent_curved']:.3f} ({c['r2_curved']:.3f}) "
                     f"| {up} | {c['max_over_mean_speed']:.2f} | {c['keys_per_second_per_joint']:.1f}, "
                     f"{c['keys_per_second_per_joint_bezier']:.1f}, {c['keys_per_second_per_joint_constant']:.1f}; "
                     f"{c['keys_per_second_per_joint_staircase']:.1f} "
                     f"| {c['seconds']:.2f} / {c['seconds_constant']:.2f} s | {gap}; {c['chalk_gap_staircase_max']:.3f}; "
                     f"{c['contact_share_change_max']:.3f} |")
    return lines + [""] + played_markdown(m["cases"])
