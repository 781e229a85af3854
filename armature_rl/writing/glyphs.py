"""Letters as strokes of the Alphabet of Movement (thesis sec. 7.2.2): lines and circle arcs.

A glyph set is a JSON preset under ``presets/glyphs``::

    {"format": "armature_rl.glyphs", "version": 1, "name", "cap_height": 1.0,
     "x_height", "descender", "glyphs": {"A": {"advance": 0.98, "strokes": [stroke, ...]}, ...}}

in a unit letter cell: the baseline is y = 0, capitals are 1 high, x runs
from 0 to the glyph's ``advance`` (the pen moves on by that much to the next
letter). A stroke is drawn pen-down in one go: a list of primitives joined
end to end, each ``["line", [x0, y0], [x1, y1]]`` or
``["arc", [cx, cy], radius, start_deg, end_deg]`` (counter-clockwise when
end_deg > start_deg, clockwise otherwise; at most one full turn).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable

import numpy as np

from ..common.errors import ArmatureRLError
from ..drawing.figures import densify
from ..common.presets import SHIPPED_PRESETS, read_json_file
from ..common.values import is_real

GLYPH_FORMAT = "armature_rl.glyphs"
GLYPH_VERSION = 1
GLYPH_KIND = "glyphs"
DEFAULT_GLYPH_SET = "single_stroke"
# What a text on the board may be made of; every shipped set has all of them.
REQUIRED_CHARS = ("ABCDEFGHIJKLMNOPQRSTUVWXYZ" "abcdefghijklmnopqrstuvwxyz" "0123456789" " .,-?!'")
# A primitive's start within this of the previous one's end is joined to it: a ten-thousandth of
# the cap height is far below the arm's accuracy, and lets a hand-written file round its numbers.
JOIN_TOLERANCE = 1e-4
# Coordinates beyond this many cap heights from the cell are a typing mistake, not a letter.
CELL_LIMIT = 10.0


@dataclass(frozen=True)
class Line:
    start: tuple[float, float]
    end: tuple[float, float]

    def length(self) -> float:
        return math.dist(self.start, self.end)

    def sample(self, spacing: float) -> np.ndarray:
        return densify(np.array([self.start, self.end], dtype=float), spacing)


@dataclass(frozen=True)
class Arc:
    center: tuple[float, float]
    radius: float
    start_deg: float
    end_deg: float

    def point(self, degrees: float) -> tuple[float, float]:
        angle = math.radians(degrees)
        return (self.center[0] + self.radius * math.cos(angle), self.center[1] + self.radius * math.sin(angle))

    @property
    def start(self) -> tuple[float, float]:
        return self.point(self.start_deg)

    @property
    def end(self) -> tuple[float, float]:
        return self.point(self.end_deg)

    def length(self) -> float:
        return abs(math.radians(self.end_deg - self.start_deg)) * self.radius

    def sample(self, spacing: float) -> np.ndarray:
        # Chords no longer than ``spacing``, like densify: the points lie on the true arc.
        count = max(int(math.ceil(self.length() / spacing)), 1) + 1
        angles = np.radians(np.linspace(self.start_deg, self.end_deg, count))
        return np.column_stack([self.center[0] + self.radius * np.cos(angles),
                                self.center[1] + self.radius * np.sin(angles)])


Primitive = Line | Arc


@dataclass(frozen=True)
class Glyph:
    char: str
    advance: float
    strokes: tuple[tuple[Primitive, ...], ...]

    def length(self) -> float:
        """The pen-down length of the glyph in cell units."""
        return sum(p.length() for stroke in self.strokes for p in stroke)


@dataclass(frozen=True)
class GlyphSet:
    name: str
    glyphs: dict  # char -> Glyph
    cap_height: float
    x_height: float
    descender: float
    definition: dict

    def __getitem__(self, char: str) -> Glyph:
        return self.glyphs[char]

    def __contains__(self, char: object) -> bool:
        return char in self.glyphs

    def chars(self) -> str:
        return "".join(self.glyphs)


def glyph_strokes(glyph: Glyph, spacing: float) -> list[np.ndarray]:
    """Each stroke of ``glyph`` as a polyline (m, 2) in cell units, no two consecutive points
    farther apart than ``spacing``; every primitive's ends (the corners) are among the points."""
    if not (is_real(spacing) and spacing > 0):
        raise ArmatureRLError(f"glyph sampling spacing must be a positive length, got {spacing!r:.40}")
    strokes = []
    for stroke in glyph.strokes:
        pieces = [stroke[0].sample(spacing)]
        # Each next piece starts where the last ended: drop its first point, not a corner twice.
        pieces.extend(p.sample(spacing)[1:] for p in stroke[1:])
        strokes.append(np.concatenate(pieces))
    return strokes


def _number(value, where: str, what: str) -> float:
    if not is_real(value):
        raise ArmatureRLError(f"{where}: {what} must be a number, got {value!r:.40}")
    if abs(value) > 1e6:
        raise ArmatureRLError(f"{where}: {what} {value:g} is too large for a letter cell")
    return float(value)


def _point(value, where: str, what: str) -> tuple[float, float]:
    if not isinstance(value, list) or len(value) != 2:
        raise ArmatureRLError(f"{where}: {what} must be a pair of numbers [x, y], got {value!r:.40}")
    x, y = (_number(v, where, what) for v in value)
    if max(abs(x), abs(y)) > CELL_LIMIT:
        raise ArmatureRLError(f"{where}: {what} [{x:g}, {y:g}] is more than {CELL_LIMIT:g} cap heights "
                              "from the letter cell")
    return x, y


def _primitive(data, where: str) -> Primitive:
    kind = data[0] if isinstance(data, list) and data else None
    if kind == "line":
        if len(data) != 3:
            raise ArmatureRLError(f"{where}: a line is [\"line\", [x0, y0], [x1, y1]], got {data!r:.60}")
        start, end = _point(data[1], where, "the start"), _point(data[2], where, "the end")
        if math.dist(start, end) <= JOIN_TOLERANCE:
            raise ArmatureRLError(f"{where}: the line's start and end are the same point")
        return Line(start, end)
    if kind == "arc":
        if len(data) != 5:
            raise ArmatureRLError(f"{where}: an arc is [\"arc\", [cx, cy], radius, start_deg, end_deg], "
                                  f"got {data!r:.60}")
        center = _point(data[1], where, "the centre")
        radius = _number(data[2], where, "the radius")
        start, end = _number(data[3], where, "start_deg"), _number(data[4], where, "end_deg")
        if not 0 < radius <= CELL_LIMIT:
            raise ArmatureRLError(f"{where}: the radius must be positive and at most {CELL_LIMIT:g}, "
                                  f"got {radius:g}")
        if not 0 < abs(end - start) <= 360:
            raise ArmatureRLError(f"{where}: an arc turns by more than 0 and at most 360 degrees, "
                                  f"this one by {end - start:g}")
        return Arc(center, radius, start, end)
    raise ArmatureRLError(f"{where}: a primitive is [\"line\", ...] or [\"arc\", ...], got {data!r:.60}")


def glyph_from_dict(char: str, data, set_name: str) -> Glyph:
    where = f"glyph set {set_name!r}, glyph {char!r}"
    if not isinstance(char, str) or len(char) != 1 or char == "\n":
        raise ArmatureRLError(f"glyph set {set_name!r}: {char!r:.20} is not one character (a key of 'glyphs')")
    if not isinstance(data, dict):
        raise ArmatureRLError(f"{where}: must be an object {{\"advance\", \"strokes\"}}")
    advance = _number(data.get("advance"), where, "'advance'")
    if not 0 < advance <= CELL_LIMIT:
        raise ArmatureRLError(f"{where}: 'advance' must be positive and at most {CELL_LIMIT:g}, got {advance:g}")
    raw = data.get("strokes")
    if not isinstance(raw, list):
        raise ArmatureRLError(f"{where}: 'strokes' must be a list of strokes (an empty one for a space)")
    strokes = []
    for s, stroke in enumerate(raw, 1):
        if not isinstance(stroke, list) or not stroke:
            raise ArmatureRLError(f"{where}, stroke {s}: must be a non-empty list of primitives")
        primitives = [_primitive(p, f"{where}, stroke {s}, primitive {k}") for k, p in enumerate(stroke, 1)]
        for k, (before, after) in enumerate(zip(primitives[:-1], primitives[1:]), 2):
            gap = math.dist(before.end, after.start)
            if gap > JOIN_TOLERANCE:
                raise ArmatureRLError(f"{where}, stroke {s}, primitive {k}: starts {gap:.3g} away from where "
                                      "the one before ends (a stroke is drawn in one go: start a new stroke)")
        strokes.append(tuple(primitives))
    return Glyph(char, advance, tuple(strokes))


def glyph_set_from_dict(data) -> GlyphSet:
    if not isinstance(data, dict):
        raise ArmatureRLError("a glyph set must be a JSON object")
    name = data.get("name")
    if not isinstance(name, str) or not name.strip():
        raise ArmatureRLError("a glyph set needs a non-empty string 'name'")
    where = f"glyph set {name!r}"
    if data.get("format") != GLYPH_FORMAT:
        raise ArmatureRLError(f"{where}: 'format' must be {GLYPH_FORMAT!r}, got {data.get('format')!r:.40}")
    if data.get("version") != GLYPH_VERSION:
        raise ArmatureRLError(f"{where}: version {data.get('version')!r:.20} is not known; "
                              f"this version reads version {GLYPH_VERSION}")
    metrics = {key: _number(data.get(key), where, repr(key)) for key in ("cap_height", "x_height", "descender")}
    if not metrics["descender"] < 0 < metrics["x_height"] <= metrics["cap_height"]:
        raise ArmatureRLError(f"{where}: expected descender < 0 < x_height <= cap_height")
    raw = data.get("glyphs")
    if not isinstance(raw, dict) or not raw:
        raise ArmatureRLError(f"{where}: 'glyphs' must be an object from characters to glyphs")
    glyphs = {char: glyph_from_dict(char, g, name) for char, g in raw.items()}
    return GlyphSet(name.strip(), glyphs, definition=dict(data), **metrics)


def glyph_folders(extra: Iterable[Path | str] = ()) -> list[Path]:
    """The folders holding glyph sets, user folders first (as presets.preset_folders)."""
    folders = [Path(p) / GLYPH_KIND for p in extra]
    folders.append(SHIPPED_PRESETS / GLYPH_KIND)
    return [f for f in folders if f.is_dir()]


def glyph_set_names(extra: Iterable[Path | str] = ()) -> list[str]:
    return sorted({p.stem for folder in glyph_folders(extra) for p in folder.glob("*.json")})


def glyph_set(name: str = DEFAULT_GLYPH_SET, extra: Iterable[Path | str] = ()) -> GlyphSet:
    """A named glyph set from the user folders or the shipped presets."""
    extra = list(extra)
    for folder in glyph_folders(extra):
        path = folder / f"{name}.json"
        if path.is_file():
            return glyph_set_from_dict(read_json_file(path))
    known = ", ".join(glyph_set_names(extra)) or "none"
    raise ArmatureRLError(f"unknown glyph set {name!r}; known: {known}")
