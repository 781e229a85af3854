"""The Gymnasium env's ``rgb_array`` frames, drawn with numpy only (no bpy, no plotting library).

Two orthographic views side by side, in the thesis frame: the board seen from
the shoulder (x across, y up: the figure's outline, its vertices, the hand's
trail) and the arm seen from its side (z across toward the board, y up; the
board a vertical line at z = board_z).  Each view spans the rig's reach.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

BACKGROUND = (250, 250, 246)
BOARD = (214, 222, 214)
OUTLINE = (150, 150, 150)
ARM = (40, 40, 40)
TRAIL = (30, 110, 200)
GOAL = (210, 40, 40)
VERTEX = (120, 120, 120)


def _pixels(points: np.ndarray, axes: tuple[int, int], size: int, span: float, centre: Sequence[float]) -> np.ndarray:
    """Points (N, 3) as (column, row) pixels of a view of ``axes`` centred on ``centre``, ``span`` across."""
    u = (points[:, axes[0]] - centre[0]) / span + 0.5
    v = 0.5 - (points[:, axes[1]] - centre[1]) / span
    return np.column_stack([u * (size - 1), v * (size - 1)])


def _stamp(image: np.ndarray, pixels: np.ndarray, colour: Sequence[int], radius: int) -> None:
    """A square of ``radius`` pixels at each pixel position inside the image."""
    size = image.shape[0]
    cells = np.rint(pixels).astype(np.int64)
    for dx in range(-radius, radius + 1):
        for dy in range(-radius, radius + 1):
            x, y = cells[:, 0] + dx, cells[:, 1] + dy
            keep = (x >= 0) & (x < size) & (y >= 0) & (y < size)
            image[y[keep], x[keep]] = colour


def _polyline(image: np.ndarray, pixels: np.ndarray, colour: Sequence[int], radius: int = 0) -> None:
    """A polyline through the pixels: each piece sampled at under a pixel's spacing."""
    if len(pixels) == 1:
        _stamp(image, pixels, colour, radius)
        return
    pieces = []
    for begin, end in zip(pixels[:-1], pixels[1:]):
        count = int(np.ceil(np.abs(end - begin).max() * 2)) + 1
        pieces.append(begin + np.linspace(0.0, 1.0, count)[:, None] * (end - begin))
    _stamp(image, np.concatenate(pieces), colour, radius)


def draw_views(size: int, reach: float, board_z: float | None, joints: np.ndarray, trail: np.ndarray,
               goals: np.ndarray, current: Sequence[float], outline: np.ndarray | None) -> np.ndarray:
    """The frame (size, 2 * size, 3) uint8: the board view, then the side view; ``current`` is the goal now."""
    span = 2.2 * reach
    views = []
    for axes, centre in (((0, 1), (0.0, 0.0)), ((2, 1), (0.0 if board_z is None else board_z / 2, 0.0))):
        image = np.empty((size, size, 3), dtype=np.uint8)
        image[:] = BACKGROUND
        place = lambda points: _pixels(np.asarray(points, dtype=float), axes, size, span, centre)  # noqa: E731
        if board_z is not None and axes[0] == 2:
            _polyline(image, place([[0, -reach, board_z], [0, reach, board_z]]), BOARD, 1)
        if outline is not None and board_z is not None and axes[0] == 0:
            flat = np.column_stack([outline, np.full(len(outline), board_z)])
            _polyline(image, place(flat), OUTLINE)
        _stamp(image, place(goals), VERTEX, 1)
        _stamp(image, place([current]), GOAL, 3)
        _polyline(image, place(trail), TRAIL)
        _polyline(image, place(joints), ARM, 1)
        _stamp(image, place(joints[-1:]), ARM, 3)
        views.append(image)
    return np.concatenate(views, axis=1)
