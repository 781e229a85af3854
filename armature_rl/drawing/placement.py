"""Figures placed on a board of any rig: centred on a point, at a given size or the largest the
grid reaches (a user's bone chain has no figure presets of its own size).

A figure's size is a circle's or arc's diameter, a line's length, a polyline's larger extent.  Each
figure is centred on the board (the middle of its outline's bounds on ``centre``) at ``size`` (in
world metres, ``metres`` per task unit), or by default at the largest of the thesis's size (1, 0.9,
... 0.1 of it) whose every vertex the grid reaches within the tolerance and whose whole outline IK
reaches within `REACH_TOLERANCE`; a figure out of reach is
refused before learning, saying by how much.
"""

from __future__ import annotations

import numpy as np

from ..common.errors import ArmatureRLError
from .figures import Figure, figure_from_dict
from ..core.kinematics import reach_distances
from ..core.world import GridWorld

# A figure placed at a size of our choosing is in reach along its outline: within this many units
# of where IK puts the hand, checked every REACH_SPACING units (as a text's strokes are).
REACH_TOLERANCE, REACH_SPACING = 1.0, 2.0
SCALES = tuple(k / 10 for k in range(10, 0, -1))  # of the thesis's size, tried largest first
# What an out-of-reach message suggests, with a size given and without one.
COMMAND_LINE_HINTS = ("give a smaller --size, or none", "move the board closer")


def figure_size(figure: Figure) -> float:
    """A figure's overall size on the board: an arc's diameter, a line's length, else its larger extent."""
    kind = figure.definition.get("kind")
    if kind == "arc":
        return 2.0 * float(figure.definition["radius"])
    if kind == "line":
        return figure.length()
    return float(np.ptp(figure.outline(), axis=0).max())


def placed(figure: Figure, centre, scale: float) -> Figure:
    """``figure`` scaled by ``scale`` about the middle of its outline's bounds, moved onto ``centre``."""
    outline = figure.outline()
    middle = (outline.min(axis=0) + outline.max(axis=0)) / 2

    def move(point) -> list:
        return [float(c) for c in np.asarray(centre) + scale * (np.asarray(point, dtype=float) - middle)]

    data = {key: value for key, value in figure.definition.items() if key != "description"}
    data["name"] = figure.name
    if data.get("kind") == "arc":
        data["center"], data["radius"] = move(data.get("center", (0, 0))), scale * float(data["radius"])
    elif data.get("kind") == "line":
        data["start"], data["end"] = move(data["start"]), move(data["end"])
    else:
        data["points"] = [move(p) for p in figure.points]
    return figure_from_dict(data)


def outline_in_reach(rig, figure: Figure) -> bool:
    """Whether IK puts the hand within `REACH_TOLERANCE` of every point of ``figure``'s outline on
    the board, checked every `REACH_SPACING` units."""
    points = figure.with_spacing(REACH_SPACING).vertices(rig.board_z)
    return bool(reach_distances(rig, points, enough=REACH_TOLERANCE).max() <= REACH_TOLERANCE)


def place_figures(world: GridWorld, figures: list, centre, tolerance: float, metres: float,
                  size: float | None, hints: tuple[str, str] = COMMAND_LINE_HINTS) -> list:
    """Each figure centred on the board, at ``size`` metres or the largest of `SCALES` the grid reaches
    (every vertex's grid limit within ``tolerance``); a figure out of reach is a user error saying by how much.
    ``metres``: world metres per task unit."""
    rig = world.rig
    out = []
    for figure in figures:
        scales = [size / metres / figure_size(figure)] if size is not None else SCALES
        worst = None
        for scale in scales:
            candidate = placed(figure, centre, scale)
            limits = world.grid_limits(candidate.vertices(rig.board_z))[1]
            # At a size of our choosing the whole outline is within the arm's reach, not only the
            # vertices: an arc that bulges past the reach between them is drawn at the reach's edge,
            # where the fine corridor breaks up (a metarig arm's full-size circle left it by 3.3).
            if max(limits) <= tolerance and (size is not None or outline_in_reach(rig, candidate)):
                out.append(candidate)
                break
            worst = (max(limits), scale)
        else:
            limit, scale = worst
            shown = f"{size:g} m" if size is not None else f"{figure_size(figure) * scale * metres:.3g} m (the smallest tried)"
            raise ArmatureRLError(
                f"figure {figure.name!r} at {shown} on the board is out of reach of the chain: a vertex is "
                f"{limit * metres:.3g} m ({limit:.2f} units) from the nearest grid pose's hand, "
                f"{(limit - tolerance) * metres:.3g} m over the tolerance {tolerance:g}"
                + f" ({hints[0] if size is not None else hints[1]})")
    return out
