"""The record of a written text: a figure record (it bakes, exports and loads as one) with the
text, its letters' ideal strokes and the pen state of every pose; and its metrics per letter."""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ..core.actions import replay
from ..drawing.chalk import SAMPLES_PER_STEP, distances_to_segments, interpolated_poses, pen_mask, pen_of_samples
from ..drawing.figures import MAX_NAME_BYTES
from ..files.records import _points, _round, record_head, segment_entries
from .sketch import SketchLayout
from .text_layout import TextLayout
from .text_job import WritingResult

# Chalk is "stray" where the tip touches the board with the pen up farther than this from every
# stroke of the text (lifting off a stroke's end and landing on the next one's start touch there).
STRAY_DISTANCE = 1.5


def pose_pen(result: WritingResult) -> list[bool]:
    """One pen flag per pose: each action's pose takes its segment's, and a stroke's first pose (where
    the landing ends) is down too, so the chalk starts where the stroke does."""
    flags = [True]
    for segment, pen in zip(result.segments, result.pen):
        if pen:
            flags[-1] = True
        flags.extend([pen] * len(segment.actions))
    return flags


def text_name(text: str) -> str:
    """The figure name of a text: on one line, cut to Blender's name length."""
    name = " ".join(text.split()) or "text"
    if len(name.encode("utf-8")) <= MAX_NAME_BYTES:
        return name
    while len((name + "...").encode("utf-8")) > MAX_NAME_BYTES:
        name = name[:-1]
    return name.rstrip() + "..."


def text_metrics(rig, poses: np.ndarray, pen: Sequence[bool], owners: np.ndarray, layout: TextLayout,
                 contact: float) -> dict:
    """Per letter and for the whole text: the pen-down path against the letter's strokes (largest
    and mean distance in the board plane, and the strokes' largest distance from the path), the
    share of the pen-down path in contact; and whether the tip touched the board with the pen up
    away from the strokes (stray chalk: beyond `STRAY_DISTANCE` of every stroke).  ``owners``
    gives each pose's letter (its index in the layout)."""
    k = SAMPLES_PER_STEP
    hand = rig.forward_kinematics(interpolated_poses(poses, k))
    down = pen_of_samples(pen, k)
    touching = pen_mask(hand, rig.board_z, contact)
    # A sample takes the pose it moves to, and a sample at a pose that pose (a tap's is its letter's).
    owner = np.repeat(np.asarray(owners)[1:], k)
    owner[::k] = np.asarray(owners)[:-1]
    owner = np.append(owner, owners[-1])
    letters, worst, means = [], [], []
    for index, letter in enumerate(layout.letters):
        mine = down & (owner == index)
        strokes = [np.asarray(s, dtype=float)[:, :2] for s in letter.strokes]
        starts = np.concatenate([s[:-1] if len(s) > 1 else s for s in strokes])
        ends = np.concatenate([s[1:] if len(s) > 1 else s for s in strokes])
        drawn = mine & touching
        entry = {"char": letter.char, "path_to_strokes_max": None, "path_to_strokes_mean": None,
                 "strokes_to_path_max": None, "contact_share": _round(touching[mine].mean()) if mine.any() else 0.0}
        if drawn.any():
            to_strokes = distances_to_segments(hand[drawn, :2], starts, ends)
            path = hand[:, :2]
            both = drawn[:-1] & drawn[1:] & (owner[:-1] == owner[1:])
            ideal = np.concatenate(strokes)
            # Every drawn sample counts, alone too: a stroke shorter than one grid move (the dot of an
            # "i" at small heights) is a tap of the tip, drawn by no segment of the path.
            to_path = distances_to_segments(ideal, path[drawn], path[drawn])
            if both.any():
                to_path = np.minimum(to_path, distances_to_segments(ideal, path[:-1][both], path[1:][both]))
            entry.update(path_to_strokes_max=_round(to_strokes.max()), path_to_strokes_mean=_round(to_strokes.mean()),
                         strokes_to_path_max=_round(to_path.max()))
            worst.append(to_strokes.max())
            means.append(to_strokes.mean())
        else:
            worst.append(np.inf)
        letters.append(entry)
    lifted = ~down & touching
    stray_max = 0.0
    if lifted.any():
        every = [np.asarray(s, dtype=float)[:, :2] for s in layout.strokes()]
        starts = np.concatenate([s[:-1] if len(s) > 1 else s for s in every])
        ends = np.concatenate([s[1:] if len(s) > 1 else s for s in every])
        stray_max = float(distances_to_segments(hand[lifted, :2], starts, ends).max())
    # The whole text under the figure records' names (what tables, panel and report show), pen down only.
    return {"letters": letters,
            "path_to_figure_max": _round(max(worst)) if np.all(np.isfinite(worst)) else None,
            "path_to_figure_mean": _round(np.mean(means)) if means else None,
            "figure_to_path_max": (_round(max(e["strokes_to_path_max"] for e in letters))
                                   if all(e["strokes_to_path_max"] is not None for e in letters) else None),
            "contact_share": _round(touching[down].mean()) if down.any() else 0.0,
            "pen_up_touching_share": _round(lifted.sum() / max(int((~down).sum()), 1)),
            "stray_chalk": bool(stray_max > STRAY_DISTANCE),
            "stray_distance_max": _round(stray_max),
            "deepest": _round(max(float((hand[:, 2] - rig.board_z).max()), 0.0)),
            "contact": float(contact)}


def pose_owners(result: WritingResult, count: int) -> np.ndarray:
    """Each pose's letter (its index in the layout): the start the first letter's, then each
    action's pose its segment's."""
    owners = np.full(count, result.letters[0] if result.letters else -1)
    position = 1
    for segment, letter in zip(result.segments, result.letters):
        owners[position:position + len(segment.actions)] = letter
        position += len(segment.actions)
    return owners


def writing_record(result: WritingResult) -> dict:
    """The JSON object of a learned text: a figure record whose figure is the text, plus
    ``text``, ``letters`` (each with its ideal strokes in the thesis frame), ``pen`` (one flag per
    pose) and, in ``metrics.drawing``, the text's metrics per letter."""
    world = result.world
    rig = world.rig
    start_pose = list(rig.pose_of_state(result.start_state))
    poses, hand = replay(rig, start_pose, result.actions)
    pen = pose_pen(result)
    owners = pose_owners(result, len(poses))
    first = np.asarray(world.hand(result.start_state), dtype=float)
    vertices = [first] + [np.asarray(g, dtype=float) for g in result.goals]
    ends = [np.asarray(world.hand(s.end_state), dtype=float) for s in result.segments]
    errors = [float(np.linalg.norm(e - g)) for e, g, p in zip(ends, vertices[1:], result.pen) if p]
    layout = result.layout
    drawing = text_metrics(rig, poses, pen, owners, layout, result.params.contact)
    name = text_name(layout.text)
    definition = (layout.definition(name, result.options) if isinstance(layout, SketchLayout) else
                  {"name": name, "kind": "text", "text": layout.text, "lines": list(layout.lines),
                   "height": layout.height, "options": result.options})
    figure = {"name": name, "vertices": _points(vertices), "definition": definition}
    return {
        **record_head(rig, figure, result.params, result.seed, start_pose, result.actions),
        "segments": [entry | {"pen": bool(p), "letter": int(k)} for entry, p, k in
                     zip(segment_entries(rig, vertices, result.segments), result.pen, result.letters)],
        "poses": _points(poses),
        "hand": _points(hand),
        "pen": [bool(p) for p in pen],
        "text": layout.text,
        "letters": [{"char": letter.char, "line": letter.line, "strokes": [_points(s) for s in letter.strokes]}
                    for letter in layout.letters],
        "metrics": {
            # Chalk laid with the pen up is a mistake on the board, as an unreached stroke is.
            "complete": result.complete and not drawing["stray_chalk"],
            "max_vertex_error": _round(max(errors) if errors else 0.0),
            "mean_vertex_error": _round(sum(errors) / len(errors) if errors else 0.0),
            "steps": len(result.actions),
            "optimal_steps": None,
            "train_steps": int(sum(s.train_steps for s in result.segments)),
            "reused_segments": result.reused,
            "learned_segments": len(result.segments) - result.reused,
            "seconds": _round(result.seconds),
            "corridor_note": "; ".join(result.corridor_notes) or None,
            "drawing": drawing,
        },
    }
