"""Figures on the board (thesis chapter 6): vertices in the plane z = c.

A figure preset is a JSON object of one of three kinds:
- ``arc``: ``center`` [x, y], ``radius``, ``start_deg``, ``end_deg``, ``vertices``
  (a full circle is an arc from 0 to 360; its last vertex closes it);
- ``line``: ``start`` [x, y], ``end`` [x, y], ``vertices`` (evenly spaced);
- ``polyline``: ``points`` [[x, y], ...] taken as they are.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable, Sequence

import numpy as np

from ..common.errors import ArmatureRLError
from ..common.presets import check_texts, load_preset, preset_names
from ..common.values import is_real

THESIS_FIGURES = ("circle", "semicircle", "quartercircle", "hline", "vline", "sline", "bsline")
# Each vertex is a learning task: more is a mistake (and would fill memory).
MAX_VERTICES = 10_000
# Blender cuts a name at 63 bytes (of UTF-8): a longer figure name would not be found again in a scene.
MAX_NAME_BYTES = 63
# Thesis units between the points of an ideal figure's outline (what metrics measure against).
OUTLINE_SPACING = 0.25
# A stroke turning by more than this at one of its points has a corner there (a vertex of its own).
CORNER_DEGREES = 20.0


@dataclass(frozen=True)
class Figure:
    name: str
    points: tuple  # ((x, y), ...) on the board: the vertices the learner chains
    definition: dict

    def vertices(self, board_z: float) -> np.ndarray:
        """The vertices in the thesis frame, (n, 3), on the plane z = board_z."""
        xy = np.asarray(self.points, dtype=float)
        return np.column_stack([xy, np.full(len(xy), float(board_z))])

    def outline(self, spacing: float = OUTLINE_SPACING) -> np.ndarray:
        """The ideal figure as a dense polyline (m, 2) on the board, from its definition:
        an arc's true curve (not the chords between its vertices), a line, or the polyline."""
        kind = self.definition.get("kind")
        if kind == "stroke":  # a pen stroke of a text: its true shape, densely sampled
            return densify(np.asarray(self.definition["path"], dtype=float), spacing)
        if kind == "arc":
            cx, cy = self.definition.get("center", (0, 0))
            radius = float(self.definition["radius"])
            start, end = float(self.definition["start_deg"]), float(self.definition["end_deg"])
            count = max(int(math.ceil(abs(math.radians(end - start)) * radius / spacing)), 1) + 1
            angles = np.radians(np.linspace(start, end, count))
            return np.column_stack([cx + radius * np.cos(angles), cy + radius * np.sin(angles)])
        return densify(np.asarray(self.points, dtype=float), spacing)

    def length(self) -> float:
        """The length of the ideal figure on the board."""
        outline = self.outline()
        return float(np.linalg.norm(np.diff(outline, axis=0), axis=1).sum())

    def with_spacing(self, spacing: float) -> "Figure":
        """The same figure with a vertex about every ``spacing`` units along it (sec. 6.2's
        chaining, with more vertices); an arc's vertices lie on the arc, a polyline keeps its corners."""
        if not (math.isfinite(spacing) and spacing > 0):
            raise ArmatureRLError(f"vertex spacing must be a positive length, got {spacing}")
        kind = self.definition.get("kind")
        if kind == "stroke":
            return stroke_figure(self.name, self.definition["path"], spacing)
        if kind in ("arc", "line"):
            count = max(int(round(self.length() / spacing)), 1) + 1
            if count > MAX_VERTICES:
                raise ArmatureRLError(f"figure {self.name!r} would get {count} vertices at spacing "
                                      f"{spacing:g}; at most {MAX_VERTICES}: use a larger spacing")
            return figure_from_dict(dict(self.definition, vertices=count))
        corners = np.asarray(self.points, dtype=float)
        points = [corners[0]]
        for a, b in zip(corners[:-1], corners[1:]):
            pieces = max(int(round(np.linalg.norm(b - a) / spacing)), 1)
            points.extend(a + (b - a) * (k / pieces) for k in range(1, pieces + 1))
        if len(points) > MAX_VERTICES:
            raise ArmatureRLError(f"figure {self.name!r} would get {len(points)} vertices at spacing "
                                  f"{spacing:g}; at most {MAX_VERTICES}: use a larger spacing")
        return figure_from_dict(dict(self.definition, points=[[float(x), float(y)] for x, y in points]))


def densify(points: np.ndarray, spacing: float) -> np.ndarray:
    """A polyline (n, d) with points added so no two consecutive are farther apart than ``spacing``."""
    points = np.asarray(points)
    if len(points) < 2:
        return points[:1].astype(float)
    gaps = points[1:] - points[:-1]
    pieces = np.sqrt(np.einsum("ij,ij->i", gaps, gaps)) / spacing
    # Where a length is within rounding of a whole number of spacings, it is measured again as the 1-D
    # norm it always was: the row-wise sum may differ in the last bit, and ceil would cut once more.
    edge = np.flatnonzero(np.abs(pieces - np.round(pieces)) < 1e-9)
    pieces[edge] = [np.linalg.norm(gaps[k]) / spacing for k in edge]
    counts = np.maximum(np.ceil(pieces).astype(np.int64), 1)
    owner = np.repeat(np.arange(len(gaps)), counts)
    share = (np.arange(len(owner)) - np.repeat(np.cumsum(counts) - counts, counts) + 1) / counts[owner]
    return np.concatenate([points[:1], points[:-1][owner] + gaps[owner] * share[:, None]])


def _pair(value, where: str) -> tuple[float, float]:
    if (not isinstance(value, (list, tuple)) or len(value) != 2
            or not all(is_real(v) for v in value)):
        raise ArmatureRLError(f"{where} must be a pair of numbers [x, y], got {value!r}")
    return float(value[0]), float(value[1])


def _number(data: dict, key: str, where: str) -> float:
    value = data.get(key)
    if not is_real(value):
        raise ArmatureRLError(f"{where}: {key!r} must be a number, got {value!r:.40}")
    return float(value)


def _count(data: dict, where: str) -> int:
    value = data.get("vertices")
    if isinstance(value, bool) or not isinstance(value, int) or not 2 <= value <= MAX_VERTICES:
        raise ArmatureRLError(f"{where}: 'vertices' must be a whole number from 2 to {MAX_VERTICES}, "
                              f"got {value!r:.40}")
    return value


def figure_from_dict(data: dict) -> Figure:
    if not isinstance(data, dict):
        raise ArmatureRLError("a figure must be a JSON object")
    name = data.get("name")
    if not isinstance(name, str) or not name.strip():
        raise ArmatureRLError("a figure needs a non-empty string 'name'")
    check_texts(data, "a figure")
    if len(name.strip().encode("utf-8")) > MAX_NAME_BYTES:
        raise ArmatureRLError(f"figure name {name.strip()[:20]!r}... is longer than Blender's "
                              f"{MAX_NAME_BYTES} bytes")
    where = f"figure {name!r}"
    kind = data.get("kind")
    if kind == "arc":
        cx, cy = _pair(data.get("center", [0, 0]), f"{where}: 'center'")
        radius = _number(data, "radius", where)
        if radius <= 0:
            raise ArmatureRLError(f"{where}: 'radius' must be positive")
        start, end = _number(data, "start_deg", where), _number(data, "end_deg", where)
        angles = np.radians(np.linspace(start, end, _count(data, where)))
        points = [(cx + radius * math.cos(a), cy + radius * math.sin(a)) for a in angles]
    elif kind == "line":
        (x0, y0), (x1, y1) = _pair(data.get("start"), f"{where}: 'start'"), _pair(data.get("end"), f"{where}: 'end'")
        if (x0, y0) == (x1, y1):
            raise ArmatureRLError(f"{where}: 'start' and 'end' are the same point")
        fractions = np.linspace(0.0, 1.0, _count(data, where))
        points = [(x0 + f * (x1 - x0), y0 + f * (y1 - y0)) for f in fractions]
    elif kind == "polyline":
        raw = data.get("points")
        if not isinstance(raw, list) or not 2 <= len(raw) <= MAX_VERTICES:
            raise ArmatureRLError(f"{where}: 'points' must be a list of 2 to {MAX_VERTICES} [x, y]")
        points = [_pair(p, f"{where}: point {i + 1}") for i, p in enumerate(raw)]
    else:
        raise ArmatureRLError(f"{where}: 'kind' must be 'arc', 'line' or 'polyline', got {kind!r}")
    if not all(math.isfinite(x) and math.isfinite(y) for x, y in points):
        raise ArmatureRLError(f"{where}: its vertices are too far out (not finite numbers)")
    # Round so the vertices read the same in every file they are written to.
    # (Python floats: numpy's round multiplies by 1e9 first, which overflows near 1e300.)
    points = tuple((round(float(x), 9) + 0.0, round(float(y), 9) + 0.0) for x, y in points)
    return Figure(name.strip(), points, dict(data))


def load_figure(name: str, extra: Iterable = ()) -> Figure:
    return figure_from_dict(load_preset("figures", name, extra))


def figure_names(extra: Iterable = ()) -> list[str]:
    return preset_names("figures", extra)


def polyline_figure(name: str, points: Sequence[Sequence[float]]) -> Figure:
    return figure_from_dict({"name": name, "kind": "polyline", "points": [list(p) for p in points]})


def stroke_figure(name: str, path, spacing: float) -> Figure:
    """A pen stroke of a text as a figure: its outline the true ``path`` (m, 2); its vertices about
    every ``spacing`` units along it, and at its corners (where it turns by more than
    `CORNER_DEGREES`), so a letter's corners stay sharp."""
    path = np.atleast_2d(np.asarray(path, dtype=float))[:, :2]
    if len(path) < 2:
        path = np.vstack([path, path + [1e-3, 0.0]])
    steps = np.linalg.norm(np.diff(path, axis=0), axis=1)
    along = np.concatenate([[0.0], np.cumsum(steps)])
    directions = np.diff(path, axis=0)
    turn = np.zeros(len(path), dtype=bool)
    if len(path) > 2:
        a, b = directions[:-1], directions[1:]
        cosine = (a * b).sum(axis=1) / np.maximum(np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1), 1e-12)
        turn[1:-1] = cosine < math.cos(math.radians(CORNER_DEGREES))
    corners = np.concatenate([[0], np.flatnonzero(turn), [len(path) - 1]])
    wanted = [0.0]
    for first, last in zip(corners[:-1], corners[1:]):
        length = along[last] - along[first]
        pieces = max(int(round(length / spacing)), 1)
        wanted.extend(along[first] + length * np.arange(1, pieces + 1) / pieces)
    wanted = np.asarray(wanted)
    points = np.column_stack([np.interp(wanted, along, path[:, 0]), np.interp(wanted, along, path[:, 1])])
    if len(points) > MAX_VERTICES:
        raise ArmatureRLError(f"stroke {name!r} would get {len(points)} vertices at spacing {spacing:g}; "
                              f"at most {MAX_VERTICES}: use a larger spacing")
    points = tuple((round(float(x), 9) + 0.0, round(float(y), 9) + 0.0) for x, y in points)
    return Figure(name, points, {"name": name, "kind": "stroke", "path": path.tolist()})
