"""The entries of `make mutants` (tools/mutants.py): each the exact text one mutant changes, what it
becomes, and the pytest arguments (its own tests) that must fail on it.  The text is found by
searching the extension's sources, so an entry names no file; give it enough of its line to occur
exactly once.  A note starting with "equivalent" argues why a survivor changes no behaviour."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Mutant:
    old: str
    new: str
    tests: tuple
    note: str = ""

    @property
    def equivalent(self) -> bool:
        return self.note.startswith("equivalent")


def M(old: str, new: str, *tests: str, note: str = "") -> Mutant:
    return Mutant(old, new, tests, note)


E_MUT = "tests/engine/test_mutants.py"
E_R3 = "tests/engine/test_round3.py"
E_TIMING = "tests/engine/test_timing.py"
E_KEYS = "tests/engine/test_key_fit.py"
E_CORRIDOR = "tests/engine/test_corridor.py"
E_PLACE = "tests/engine/test_placement.py"
E_SWEEP = "tests/engine/test_sweep.py"
E_TEXT = "tests/engine/test_text_record.py"
E_LAYOUT = "tests/engine/test_text_layout.py"
B_UC = "tests/blender/test_user_chain.py"
B_CHAIN = "tests/blender/test_chain.py"
B_DRAW = "tests/blender/test_panel_draw.py"
B_TRACES = "tests/blender/test_traces.py"

MUTANTS = [
    # --- core/chain.py: the frame's similarity check -------------------------------------------
    M("if not (scale > 0) or not np.allclose(linear @ linear.T, scale * scale * np.eye(3), "
      "atol=1e-6 * scale * scale) \\", "if not (scale > 0) \\", E_MUT),
    M("if not (scale > 0) or", "if not (scale != 0) or", E_MUT),
    # --- drawing/chalk.py ----------------------------------------------------------------------
    M("cell = radius + 0.5 * float(np.sqrt(length2.max())) + 1e-9",
      "cell = radius + 0.25 * float(np.sqrt(length2.max())) + 1e-9", E_MUT),
    M('t = np.clip(np.einsum("ij,ij->i", rel, direction[which]) / safe2[which], 0.0, 1.0)',
      't = np.clip(np.einsum("ij,ij->i", rel, direction[which]) / safe2[which], 0.0, 1.5)', E_MUT),
    M("for offset in np.stack(np.meshgrid(*[(-1, 0, 1)] * dims", "for offset in np.stack(np.meshgrid(*[(0, 1)] * dims",
      E_MUT),
    M('side="left") - 1, 0, len(down) - 1)', 'side="right") - 1, 0, len(down) - 1)', E_MUT,
      note="equivalent: the two sides differ only at a frame equal to a pose's, where the move before (left) "
           "and the move after (right) are both down only if that pose is, and the isclose term then gives "
           "that pose's flag either way"),
    M("return down[index] | (np.isclose(frames, pose_frames[at]) & flags[at])", "return down[index]", E_MUT),
    # --- common/safe_io.py ---------------------------------------------------------------------
    M("            os.unlink(temporary)", "            pass", E_MUT),
    M("if not os.access(folder, os.W_OK | os.X_OK):", "if False:", E_MUT),
    M("        os.replace(temporary, path)\n    except BaseException:",
      "        os.replace(temporary, path); 1 / 0\n    except BaseException:", E_MUT),
    # --- writing: the word too wide, the reach search, the wrap, pen-up moves -------------------
    M("if current is None or _line_width(candidate, glyphs, letter_spacing) <= limit:",
      "if current is None or _line_width(candidate, glyphs, letter_spacing) < limit:", E_MUT),
    M("    return round(steps * HEIGHT_RESOLUTION, 6)", "    return round((steps + 1) * HEIGHT_RESOLUTION, 6)", E_LAYOUT,
      E_R3),
    M("    return round(steps * HEIGHT_RESOLUTION, 6)", "    return steps * HEIGHT_RESOLUTION", E_LAYOUT, E_R3),
    M("steps = math.floor(max_width / unit_width / HEIGHT_RESOLUTION + 1e-9)",
      "steps = math.floor(max_width / unit_width / HEIGHT_RESOLUTION)", E_LAYOUT, E_R3),
    M("    while high - low > 1:", "    while high - low > 2:", E_MUT),
    M("            if (np.asarray(reach_fn(points[order[begin:begin + CHUNK]]), dtype=float) "
      "> tolerance).any():", "            if False:", E_MUT),
    M('return params.posture_weight if params.method == "corridor" else TRAVEL_POSTURE_WEIGHT',
      'return params.posture_weight or 1.0 if params.method == "corridor" else TRAVEL_POSTURE_WEIGHT', E_R3),
    M("if args.action_map is not None and not args.action_map.strip():", "if False:", E_R3),
    # --- writing/text_record.py: the letter that owns each sample ------------------------------
    M("    owner[::k] = np.asarray(owners)[:-1]\n", "\n", E_TEXT),
    M("    owner = np.repeat(np.asarray(owners)[1:], k)", "    owner = np.repeat(np.asarray(owners)[:-1], k)", E_TEXT,
      note="equivalent on the writing job's records: it moves only the inner samples of each segment's first "
           "move to the letter before, and a letter's first segment is always its pen-up travel or landing "
           "(text_job._extend gives them the stroke's letter), whose inner samples are pen up, which no per- "
           "letter metric reads"),
    M("        mine = down & (owner == index)", "        mine = owner == index", E_TEXT),
    M("both = drawn[:-1] & drawn[1:] & (owner[:-1] == owner[1:])", "both = drawn[:-1] & drawn[1:]", E_TEXT,
      note="equivalent: drawn = mine & touching and mine holds only samples of this letter, so two "
           "neighbouring drawn samples already have the same owner"),
    # --- scene/chain.py and its neighbours -----------------------------------------------------
    M("        if facing.dot(FRONT) < 0:", "        if facing.dot(FRONT) < -2:", B_UC),
    M("    return bool(ahead[0] >= ahead[1])", "    return bool(ahead[0] <= ahead[1])", B_UC),
    M('joints[hinge]["min"], joints[hinge]["max"] = -joints[hinge]["max"] + 0.0, -joints[hinge]["min"] + 0.0',
      'joints[hinge]["min"], joints[hinge]["max"] = -joints[hinge]["max"], -joints[hinge]["min"]', B_UC),
    M("        if pbone.location.length > 0:", "        if False:", B_UC),
    M("if any(abs(s - 1.0) > 1e-6 for s in pbone.scale):", "if False:", B_UC),
    M("    if len(splits) == 1:", "    if len(splits) >= 1:", B_UC),
    M("            if np.dot(quaternions[k], quaternions[k - 1]) < 0:",
      "            if np.dot(quaternions[k], quaternions[k - 1]) > 0:", B_UC, "-k", "quaternion"),
    M("                quaternions[k] = -quaternions[k]", "                pass", B_UC, "-k", "quaternion",
      note="equivalent for every pose sequence the bake passes (a learned path: one joint one grid step, at most "
           "90 degrees, between poses): Euler.to_quaternion is the product of half-angle quaternions, so two "
           "poses one step of size d apart have dot cos(d / 2) > 0 and the flip never runs; only poses 180 "
           "degrees or more apart (no learned path) would need it"),
    M('            elif constraint.type in {"IK", "SPLINE_IK"}:', '            elif constraint.type in {"SPLINE_IK"}:',
      B_CHAIN, "-k", "fighting"),
    M("        lo, hi = _snap(lo, hi, step)\n", "\n", B_CHAIN, "-k", "dof_defaults"),
    # --- scene/user_chain.py, scene/rig.py, batch/chain.py, scene/two_arms.py, scene/bake.py ---
    M("board_z=None if board is not None else BOARD_Z, fields=PANEL)",
      "board_z=None if board is not None else BOARD_Z)",
      B_UC),
    M("    metres = rig.chain.unit * obj.matrix_world.to_scale()[0]", "    metres = rig.chain.unit",
      B_UC, "-k", "scaled_armature"),
    M('Use Bone Chain" if rig.chain is not None', 'Use Bone Chain" if rig.chain is None', B_UC),
    M("rig_id=args.id,\n                         board_z=None if board is not None else BOARD_Z)",
      "rig_id=args.id,\n                         board_z=None)", B_UC),
    M("    if ahead < 0:", "    if ahead < -1:", B_UC),
    M('return text.encode("utf-8")[:limit].decode("utf-8", "ignore")', "return text[:limit]", B_UC),
    M("        first, last = min(first, mine[0]), max(last, mine[1])", "        pass", B_UC),
    M("            if not track.mute:", "            if track.mute:", B_UC),
    # --- ui/panels.py: a misspelt property, an operator's property -----------------------------
    M('box.prop(props, "chain_board")', 'box.prop(props, "chain_bord")', B_DRAW),
    M("row.operator(\"armrl.preview\", text=\"Start\", icon='REW').at = 'START'",
      "row.operator(\"armrl.preview\", text=\"Start\", icon='REW').att = 'START'", B_DRAW),
]

# A fresh set (issue 36): the timing, key fitting, corridor, placement, traces and sweep.
# motion/timing.py (not `_gaussian_smooth`, which another change rewrites)
MUTANTS += [
    M("EXPONENT = -1.0 / 3.0", "EXPONENT = -1.0 / 2.0", E_TIMING),
    M("        capped = np.minimum(speed, cap * mean)", "        capped = speed", E_TIMING),
    M("    return tau ** 3 * (10 - 15 * tau + 6 * tau ** 2)", "    return tau ** 2 * (10 - 15 * tau + 6 * tau ** 2)",
      E_TIMING),
    M("    return 30 * tau ** 2 * (1 - tau) ** 2", "    return 30 * tau * (1 - tau) ** 2", E_TIMING),
    M("    near = np.minimum(progress, length - progress) / ease", "    near = progress / ease", E_TIMING),
    M("    return EASE_FLOOR + (1 - EASE_FLOOR) * x * x * (3 - 2 * x)", "    return 1.0 + 0.0 * x", E_TIMING),
    M("        elapsed *= duration / elapsed[-1]\n", "\n", E_TIMING),
    M("    inside = (s - span >= 0) & (s + span <= s[-1])", "    inside = s >= 0", E_TIMING),
    M("        peak = begin + int(np.argmax(turn[begin:end + 1]))", "        peak = begin", E_TIMING),
    M("            if begin > 0 and settings.landing_dwell > 0:", "            if settings.landing_dwell > 0:",
      E_TIMING),
    M("            duration = max(duration, MINIMUM_JERK_PEAK * smooth_length / (PEN_UP_PEAK * writing_mean))",
      "            duration = duration", E_TIMING),
    M("PEN_UP_PEAK = 2.5", "PEN_UP_PEAK = 5.0", E_TIMING),
    M("    writing_mean = sum(s for s, _ in written) / max(sum(r for _, r in written), 1e-12) * speed / fps",
      "    writing_mean = speed / fps", E_TIMING),
    M("        holds[pose] = max(holds[pose], settings.corner_dwell * fps)",
      "        holds[pose] = settings.corner_dwell * fps", E_TIMING,
      note="equivalent: a corner is a pose strictly inside its pen-down run (0 < k < len - 1) and a landing "
           "is a run's first pose, so no pose is both and the max always takes the corner's dwell"),
    M("    frames = np.concatenate([[0.0], np.cumsum(moves + holds[:-1])])",
      "    frames = np.concatenate([[0.0], np.cumsum(moves + holds[1:])])", E_TIMING),
    M("        moves = np.maximum(np.diff(times), LEAST_MOVE)", "        moves = np.diff(times)", E_TIMING),
    M("    down = flags[:-1] & flags[1:]  # per move", "    down = flags[:-1] | flags[1:]  # per move", E_TIMING),
    M("        if k == len(down) or down[k] != down[start]:", "        if k == len(down):", E_TIMING),
    M("    used = (curvature >= max(least_curvature, 1e-12)) & (speed > 0)",
      "    used = (curvature >= 1e-12) & (speed > 0)", E_TIMING),
    M("    mean = _trapezoid(speed, times) / duration", "    mean = speed.max() / MINIMUM_JERK_PEAK", E_TIMING),
    M("        steady = gap > half", "        steady = gap >= 0", E_TIMING),
]
# motion/key_fit.py
MUTANTS += [
    M("        if b - a < 2:", "        if b - a < 3:", E_KEYS),
    M("    middles = 0.5 * (times[1:] + times[:-1])", "    middles = times[1:]", E_KEYS),
    M("        along = np.abs(np.sum((tip - target[where]) * tangent[where], axis=1)) * (tolerance / timing)",
      "        along = np.abs(np.sum((tip - target[where]) * tangent[where], axis=1))", E_KEYS),
    M("            error[pen_mask(tip, *board) != touching[where]] = np.inf", "            pass", E_KEYS),
    M("    base[list(keep)] = True", "    base[list(keep)] = False", E_KEYS),
    M("        error = np.maximum(_near_path(tip, hands, near[where]), along)", "        error = along", E_KEYS),
    M("    segment = np.clip(near[None, :] + np.arange(-WINDOW, WINDOW + 1)[:, None], 0, max(last, 0))",
      "    segment = np.clip(near[None, :] + np.arange(0, 1)[:, None], 0, max(last, 0))", E_KEYS),
    M("        highs = np.minimum(2 * kept[np.minimum(place, len(kept) - 1)], samples - 1)",
      "        highs = np.minimum(2 * kept[np.minimum(place, len(kept) - 1)] - 1, samples - 1)", E_KEYS,
      note="equivalent: the kept key after a new one (the first and last keys are always kept, so there is "
           "one) plays its own value at its own test time whatever is added before it: that time never changes "
           "and need not be judged again"),
    M("    return [max(float(np.median(np.linalg.norm(hands[j + 1] - hands[0], axis=1))), 1e-3) for j in range(joints)]",
      "    return [1.0 for j in range(joints)]", E_KEYS),
    M("    share = np.arange(samples) / samples", "    share = np.arange(samples) / (samples - 1)", E_KEYS),
    M("    both = chalk[:-1] & chalk[1:]", "    both = chalk[:-1] | chalk[1:]", E_KEYS),
    M("            samples.append(now[3] if now[0] > goal[0] else goal[3])", "            samples.append(now[3])",
      E_KEYS),
    M("            masks[move:move + 2] = True", "            masks[move:move + 1] = True", E_KEYS),
    M("    return float(np.asarray(masks).sum(axis=0).mean() / max(seconds, 1e-12))",
      "    return float(np.asarray(masks).sum() / max(seconds, 1e-12))", E_KEYS),
]
# core/corridor.py
MUTANTS += [
    M("    gaps = np.ceil(np.abs(np.diff(poses, axis=0) / steps).max(axis=1) * 2).astype(int).clip(1)",
      "    gaps = np.ceil(np.abs(np.diff(poses, axis=0) / steps).max(axis=1)).astype(int).clip(1)", E_CORRIDOR),
    M("np.arange(-w + 1, w + 1) for w in widths]", "np.arange(-w + 1, w) for w in widths]", E_CORRIDOR),
    M("        coords = coords[np.all((coords >= 0) & (coords < counts), axis=1)]",
      "        coords = coords[np.all(coords >= 0, axis=1)]", E_CORRIDOR),
    M("        inside = (moved >= 0) & (moved < shape[joints][None])", "        inside = moved >= 0", E_CORRIDOR),
    M("        fresh = np.unique(index[(allowed[index] == candidates) & ~seen[index]])",
      "        fresh = np.unique(index[~seen[index]])", E_CORRIDOR),
    M("        elif np.any(joined & (distances <= region.radius)):", "        elif np.any(distances <= region.radius):",
      E_CORRIDOR),
    M("        gap = float(distances[joined].min()) if joined.any() else float(\"inf\")",
      "        gap = float(distances.min()) if joined.any() else float(\"inf\")", E_CORRIDOR),
    M("            if joined[np.searchsorted(states, region.state)]:", "            if True:", E_CORRIDOR),
    M("        if broken is None:\n            return found", "        if False:\n            return found",
      E_CORRIDOR),
    M("    inside = search.joined & (np.linalg.norm(search.hands - np.asarray(point, dtype=float), axis=1) <= radius)",
      "    inside = np.linalg.norm(search.hands - np.asarray(point, dtype=float), axis=1) <= radius", E_CORRIDOR),
    M("    return poses[int(np.argmin(np.abs(poses - pose).sum(axis=1)))]",
      "    return poses[int(np.argmax(np.abs(poses - pose).sum(axis=1)))]", E_CORRIDOR),
    M("        return make(*tries[number]) if number < len(tries) else None",
      "        return make(*tries[number]) if number < len(tries) - 1 else None", E_CORRIDOR),
]
# drawing/placement.py
MUTANTS += [
    M('        return 2.0 * float(figure.definition["radius"])',
      '        return float(figure.definition["radius"])', E_PLACE),
    M("    middle = (outline.min(axis=0) + outline.max(axis=0)) / 2", "    middle = outline.mean(axis=0)", E_PLACE),
    M('move(data.get("center", (0, 0))), scale * float(data["radius"])',
      'move(data.get("center", (0, 0))), float(data["radius"])',
      E_PLACE),
    M("        scales = [size / metres / figure_size(figure)] if size is not None else SCALES",
      "        scales = [size / figure_size(figure)] if size is not None else SCALES", E_PLACE),
    M("            if max(limits) <= tolerance and (size is not None or outline_in_reach(rig, candidate)):",
      "            if max(limits) <= tolerance:", E_PLACE),
    M("    return bool(reach_distances(rig, points, enough=REACH_TOLERANCE).max() <= REACH_TOLERANCE)",
      "    return bool(reach_distances(rig, points, enough=REACH_TOLERANCE).min() <= REACH_TOLERANCE)", E_PLACE),
    M('                + f" ({hints[0] if size is not None else hints[1]})")',
      '                + f" ({hints[1] if size is not None else hints[0]})")', E_PLACE),
    M("{(limit - tolerance) * metres:.3g} m over the tolerance", "{limit * metres:.3g} m over the tolerance", E_PLACE),
]
# scene/traces.py (bpy: its tests run with .venv/bin/python on the installed mutant)
MUTANTS += [
    M("    touching = pen_mask(hand, rig.board_z, figure.contact)", "    touching = pen_mask(hand, rig.board_z, 1.0)",
      B_TRACES),
    M("    if down is not None:\n        touching &= down", "    if down is not None:\n        pass", B_TRACES),
    M("        fill(fcurves[1], np.array([first, float(wiped_at)]), np.array([0.0, 1.0]),",
      "        fill(fcurves[1], np.array([first, float(wiped_at) + 5]), np.array([0.0, 1.0]),", B_TRACES),
    M("    frames[-1] = max(frames[-1], last)\n", "\n", B_TRACES,
      note="equivalent on LINEAR and BEZIER keys: the last kept point of a contact run is its last sample (the "
           "hand rests only at landings and corners, inside a run), so frames[-1] is already last; on CONSTANT "
           "keys the hand sits on the run's last point before the run ends and the mutant reveals it on "
           "arrival, arguably better"),
    M("    share = np.arange(len(times)) / (len(times) - 1)", "    share = np.arange(len(times)) / len(times)",
      B_TRACES),
    M("        if old.get(\"armrl_figure\") == figure.name:\n            remove_object(old)",
      "        if old.get(\"armrl_figure\") != figure.name:\n            remove_object(old)", B_TRACES),
    M('        return values[np.clip(np.searchsorted(times, frames, side="right") - 1, 0, len(values) - 1)]',
      '        return values[np.clip(np.searchsorted(times, frames, side="left") - 1, 0, len(values) - 1)]', B_TRACES),
    M("    frames = np.unique(np.concatenate([frames, keyed[(keyed > figure.first) & (keyed < figure.last)]]))",
      "    frames = np.unique(frames)", B_TRACES),
    M("            on_board[:, 2] = rig.board_z + BOARD_GAP_BOARD - 0.5 * chalk_width",
      "            on_board[:, 2] = rig.board_z + BOARD_GAP_BOARD + 0.5 * chalk_width", B_TRACES),
]
# research/sweep.py
MUTANTS += [
    M("        if high < low:", "        if high < low - 1:", E_SWEEP, "-k", "seeds or mistakes"),
    M("            if seed not in seeds:", "            if True:", E_SWEEP, "-k", "seeds or mistakes"),
    M("    return sorted(specs, key=lambda s: (-cost[s.preset], -points[s.figure]))",
      "    return sorted(specs, key=lambda s: (cost[s.preset], -points[s.figure]))", E_SWEEP, "-k", "longest"),
    M("        if load_rig(rig).board_z is None:", "        if False:", E_SWEEP, "-k", "seeds or mistakes"),
    M("                elif attempt < ATTEMPTS:", "                elif attempt < 1:", E_SWEEP, "-k", "killed_workers"),
    M("                    pending.appendleft((spec, attempt + 1))",
      "                    pending.append((spec, attempt + 1))",
      E_SWEEP, "-k", "killed_workers"),
    M("        data = data[:data.rfind(b\"\\n\") + 1]", "        data = data[:data.rfind(b\"\\n\")]", E_SWEEP, "-k",
      "cut_short"),
    M("    finished = {row_key(row) for row in rows if row[\"status\"] in FINISHED}",
      "    finished = {row_key(row) for row in rows}", E_SWEEP, "-k", "killed_workers"),
    M("\"steps_over_optimum\": round(metrics[\"steps\"] / optimum, 6) if optimum else None",
      "\"steps_over_optimum\": round(optimum / metrics[\"steps\"], 6) if optimum else None", E_SWEEP, "-k",
      "over_the_optimum"),
    M("        if not isinstance(row, dict) or \"status\" not in row:", "        if not isinstance(row, dict):",
      E_SWEEP, "-k", "cut_short"),
]
