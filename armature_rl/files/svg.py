"""What the chalk drew, as SVG: the pen-down path of each figure, for a web page or a pen plotter.

The path is the one the metrics measure (`drawing`): the joints interpolated
linearly between poses, the tip drawing where it is within the record's
contact distance of the board.  One ``<g>`` per figure, one ``<polyline>``
per stroke, in board units as a viewer behind the character sees the board
(as the renders do, and as a written text reads: thesis x to the left, y up;
the SVG's y is flipped); the document's width and height are in millimetres at the rig's
unit, so a plotter draws it at the size the arm did.
"""

from __future__ import annotations

import html
from typing import Sequence

import numpy as np

from ..core.actions import replay
from ..drawing.chalk import SAMPLES_PER_STEP, contact_runs, interpolated_poses, pen_mask, pen_of_samples
from .records import FigureRecord, record_rig
from ..core.rig import Rig

MARGIN = 10.0  # board units around the drawing
STROKE_WIDTH = 1.2  # the chalk's width in board units


def pen_down_strokes(record: dict, rig: Rig) -> list[np.ndarray]:
    """The strokes (each (m, 2) on the board) the tip draws along a record's string."""
    replay_on = record_rig(record, rig)
    view = FigureRecord(record)
    poses, _hand = replay(replay_on, view.start_pose, view.actions)
    hand = replay_on.forward_kinematics(interpolated_poses(poses, SAMPLES_PER_STEP))
    touching = pen_mask(hand, replay_on.board_z, view.contact)
    down = pen_of_samples(view.pen, SAMPLES_PER_STEP)  # a written text: chalk only with the pen down
    if down is not None and len(down) == len(touching):
        touching &= down
    return [hand[first:last + 1, :2] for first, last in contact_runs(touching)]


def drawing_svg(records: Sequence[dict], rig: Rig) -> str:
    """The SVG document of the records' pen-down paths."""
    # As the board is seen from behind the character (the renders' view, the way a written text
    # reads): the thesis's x points to the viewer's left.
    groups = [(FigureRecord(r).name, [s * [-1.0, 1.0] for s in pen_down_strokes(r, rig)]) for r in records]
    points = [p for _name, strokes in groups for stroke in strokes for p in stroke]
    if points:
        xy = np.asarray(points)
        x0, y0 = xy.min(axis=0) - MARGIN
        x1, y1 = xy.max(axis=0) + MARGIN
    else:
        x0, y0, x1, y1 = -MARGIN, -MARGIN, MARGIN, MARGIN
    width, height = x1 - x0, y1 - y0
    millimetres = rig.unit * 1000.0
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width * millimetres:.2f}mm" '
           f'height="{height * millimetres:.2f}mm" viewBox="{x0:.3f} {-y1:.3f} {width:.3f} {height:.3f}">',
           "<title>Armature RL: what the chalk drew</title>"]
    for name, strokes in groups:
        out.append(f'<g id="{html.escape(name, quote=True)}" fill="none" stroke="black" '
                   f'stroke-width="{STROKE_WIDTH}" stroke-linecap="round" stroke-linejoin="round">')
        out.append(f"<title>{html.escape(name)}</title>")
        for stroke in strokes:
            coordinates = " ".join(f"{x:.3f},{-y:.3f}" for x, y in stroke)
            out.append(f'<polyline points="{coordinates}"/>')
        out.append("</g>")
    out.append("</svg>")
    return "\n".join(out) + "\n"
