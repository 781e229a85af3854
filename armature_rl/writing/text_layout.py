"""Placing a text on the board: letters from a glyph set, lines, alignment, reach, pen-up travel.

Board-reading coordinates (u, v) are as a viewer behind the character reads
the board: u to the viewer's right, v up. The thesis frame's x points to the
character's left, which that viewer sees on the left, so a board point (u, v)
is the thesis point (-u, v, board_z): the words read correctly from behind.

Sizes: ``height`` is the capital height in board units; ``line_spacing``
(baseline to baseline) and ``letter_spacing`` (added after each letter) are
in letter heights, so a layout scales as a whole with its height.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from ..common.errors import ArmatureRLError
from ..drawing.figures import OUTLINE_SPACING
from .glyphs import GlyphSet, glyph_strokes
from ..common.values import is_real

ALIGNMENTS = ("left", "centre", "right")
# Stroke points above which a layout is refused (a tiny spacing on a long text would fill memory).
MAX_POINTS = 500_000
# The largest height that fits is reported to this many board units (below the arm's accuracy).
HEIGHT_RESOLUTION = 0.1
# Stroke points per reach check of the largest height's search (it stops at the first chunk out of reach).
CHUNK = 256

ReachFn = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True, eq=False)
class PlacedLetter:
    char: str
    line: int  # 0 for the first line
    origin: tuple[float, float]  # (u, v): where its cell's baseline starts on the board
    strokes_uv: tuple  # ((m, 2) board-reading polylines, ...), drawn in this order
    strokes: tuple  # the same strokes in the thesis frame, ((m, 3), ...), on z = board_z


class LaidStrokes:
    """What the writing job reads of a layout (a text's, a sketch's): the strokes of its ``letters``."""

    def strokes(self) -> list[np.ndarray]:
        """Every stroke in drawing order, in the thesis frame."""
        return [s for letter in self.letters for s in letter.strokes]

    def points(self) -> np.ndarray:
        """Every stroke point, (n, 3), in the thesis frame."""
        return np.concatenate(self.strokes())

    def bounds(self) -> tuple[float, float, float, float]:
        """(u_min, v_min, u_max, v_max) of the ink on the board."""
        uv = np.concatenate([s for letter in self.letters for s in letter.strokes_uv])
        return (*(float(v) for v in uv.min(axis=0)), *(float(v) for v in uv.max(axis=0)))

    def size(self) -> tuple[float, float]:
        """Width and height of the ink on the board."""
        u0, v0, u1, v1 = self.bounds()
        return u1 - u0, v1 - v0

    def unit_name(self, index: int) -> str:
        """What progress and notes call the ``index``-th letter: a text's its character."""
        return self.letters[index].char

    def unit_label(self, index: int) -> str:
        """The ``index``-th letter as the job's progress lists it: "H (letter 1 of 2)"."""
        return f"{self.unit_name(index)} (letter {index + 1} of {len(self.letters)})"


@dataclass(frozen=True, eq=False)
class TextLayout(LaidStrokes):
    text: str
    lines: tuple[str, ...]  # after word wrap
    height: float
    board_z: float
    letters: tuple[PlacedLetter, ...]  # the letters that leave chalk (no spaces), line by line
    glyphs: GlyphSet = field(repr=False)
    settings: dict = field(repr=False)  # layout_text's keywords besides text, glyphs and height

    def at_height(self, height: float) -> "TextLayout":
        """The same text laid out the same way at another letter height."""
        return layout_text(self.text, self.glyphs, height, **self.settings)


def to_thesis(uv: np.ndarray, board_z: float) -> np.ndarray:
    """Board-reading points (m, 2) as thesis-frame points (m, 3) on the board: x = -u, y = v."""
    uv = np.asarray(uv, dtype=float)
    return np.column_stack([-uv[:, 0], uv[:, 1], np.full(len(uv), float(board_z))])


def _positive(value, what: str) -> float:
    if not (is_real(value) and value > 0):
        raise ArmatureRLError(f"{what} must be a positive number, got {value!r:.40}")
    return float(value)


def _uv(value, what: str) -> tuple[float, float]:
    if (not isinstance(value, (list, tuple, np.ndarray)) or len(value) != 2
            or not all(is_real(v) for v in value)):
        raise ArmatureRLError(f"{what} must be a board point (u, v), got {value!r:.60}")
    return float(value[0]), float(value[1])


def _shown(text: str) -> str:
    """The text as a message quotes it: on one line, long texts cut."""
    return repr(text if len(text) <= 40 else text[:37] + "...")


def _line_width(line: str, glyphs: GlyphSet, letter_spacing: float) -> float:
    """Width of a line in letter heights: its advances and the spacing between its letters."""
    if not line:
        return 0.0
    return sum(glyphs[c].advance for c in line) + letter_spacing * (len(line) - 1)


def largest_height_within(unit_width: float, max_width: float) -> float:
    """The largest letter height, a multiple of `HEIGHT_RESOLUTION` rounded down, at which a word
    ``unit_width`` letter heights wide fits in ``max_width`` (0 if none does)."""
    steps = math.floor(max_width / unit_width / HEIGHT_RESOLUTION + 1e-9)
    while steps > 0 and _height(steps) * unit_width > max_width:
        steps -= 1  # the 1e-9 above must never round a height that overflows up
    return _height(steps)


def _height(steps: int) -> float:
    """The letter height of ``steps`` multiples of `HEIGHT_RESOLUTION`, as it is reported and then
    tried (the one tested must be that one: 12 * 0.1 is 1.2000000000000002)."""
    return round(steps * HEIGHT_RESOLUTION, 6)


def _wrap(line: str, glyphs: GlyphSet, letter_spacing: float, limit: float) -> list[str]:
    """Greedy word wrap of one line at ``limit`` letter heights; the breaking spaces go."""
    out: list[str] = []
    current = None
    for word in line.split(" "):
        candidate = word if current is None else f"{current} {word}"
        if current is None or _line_width(candidate, glyphs, letter_spacing) <= limit:
            current = candidate
        else:
            out.append(current)
            current = word
    out.append(current or "")
    return out


def layout_text(text: str, glyphs: GlyphSet, height: float, *,
                centre: Sequence[float] | None = None, origin: Sequence[float] | None = None,
                line_spacing: float = 1.6, letter_spacing: float = 0.0, align: str = "centre",
                max_width: float | None = None, spacing: float = OUTLINE_SPACING,
                board_z: float = 63.0) -> TextLayout:
    """Lay ``text`` out on the board with capitals ``height`` units high.

    Place it by ``centre``, the middle of the block from the first line's cap
    height to the last line's baseline (the default, (0, 0): in front of the
    shoulder), or by ``origin``, the point of the first baseline the lines are
    aligned on (its left end for 'left', its middle for 'centre', its right
    end for 'right'). Lines break at '\\n' and, given ``max_width`` in board
    units, between words. Strokes are sampled every ``spacing`` board units
    (at most), their corners kept.
    """
    text, height, settings = _validated(text, glyphs, height, centre=centre, origin=origin, line_spacing=line_spacing,
                                        letter_spacing=letter_spacing, align=align, max_width=max_width,
                                        spacing=spacing, board_z=board_z)
    lines = _wrapped_lines(text, glyphs, height, settings)
    letters = _placed_letters(lines, glyphs, height, settings)
    return TextLayout(text, tuple(lines), height, float(board_z), tuple(letters), glyphs, settings)


def _validated(text: str, glyphs: GlyphSet, height: float, **settings) -> tuple[str, float, dict]:
    """`layout_text`'s arguments checked: (the text, its line ends as '\\n'; the letter height; the
    layout's settings, as `TextLayout.settings` keeps them)."""
    if not isinstance(text, str):
        raise ArmatureRLError(f"the text must be a string, got {type(text).__name__}")
    text = text.replace("\r\n", "\n")
    height = _positive(height, "the letter height")
    settings["line_spacing"] = _positive(settings["line_spacing"], "the line spacing")
    spacing = settings["spacing"] = _positive(settings["spacing"], "the stroke spacing")
    if not is_real(settings["letter_spacing"]):
        raise ArmatureRLError(f"the letter spacing must be a number, got {settings['letter_spacing']!r:.40}")
    if not is_real(settings["board_z"]):
        raise ArmatureRLError(f"the board distance must be a number, got {settings['board_z']!r:.40}")
    if settings["align"] not in ALIGNMENTS:
        raise ArmatureRLError(f"align must be one of {', '.join(ALIGNMENTS)}, got {settings['align']!r:.40}")
    if settings["centre"] is not None and settings["origin"] is not None:
        raise ArmatureRLError("give the text's centre or its origin, not both")
    if settings["max_width"] is not None:
        settings["max_width"] = _positive(settings["max_width"], "the maximum line width")
    for index, char in enumerate(text):
        if char != "\n" and char not in glyphs:
            raise ArmatureRLError(f"glyph set {glyphs.name!r} has no glyph for {char!r} "
                                  f"(character {index + 1} of {_shown(text)})")
    if not any(glyphs[c].strokes for c in text if c != "\n"):
        raise ArmatureRLError(f"the text {_shown(text)} has nothing to write")
    length = sum(glyphs[c].length() for c in text if c != "\n") * height
    if length / spacing > MAX_POINTS:
        raise ArmatureRLError(f"{_shown(text)} at height {height:g} would get about {length / spacing:.0f} "
                              f"stroke points at spacing {spacing:g}; at most {MAX_POINTS}: use a larger spacing")
    return text, height, settings


def _wrapped_lines(text: str, glyphs: GlyphSet, height: float, settings: dict) -> list[str]:
    """The text's lines: broken at '\\n' and, given a maximum width, between words; a word wider than
    that is refused (`TextDoesNotFit`, with the largest letter height at which it fits)."""
    max_width, letter_spacing = settings["max_width"], settings["letter_spacing"]
    lines: list[str] = []
    for line in text.split("\n"):
        if max_width is None:
            lines.append(line)
            continue
        for wrapped in _wrap(line, glyphs, letter_spacing, max_width / height):
            width = _line_width(wrapped, glyphs, letter_spacing) * height
            if width > max_width:
                word = max(wrapped.split(" "), key=lambda w: _line_width(w, glyphs, letter_spacing))
                largest = largest_height_within(_line_width(word, glyphs, letter_spacing), max_width)
                fix = (f"the largest letter height that fits the line is {largest:g}, or give a wider line" if largest > 0
                       else "give a wider line")
                problem = (f"the word {_shown(word)} is {width:.1f} units wide at height {height:g}, "
                           f"wider than the maximum line width {max_width:g}")
                raise TextDoesNotFit(f"{problem}: {fix}", largest, problem)
            lines.append(wrapped)
    return lines


def _placed_letters(lines: list[str], glyphs: GlyphSet, height: float, settings: dict) -> list[PlacedLetter]:
    """Each letter with strokes placed on the board: the block of ``lines`` by its centre or its origin,
    each line aligned in it, its strokes sampled every ``spacing``."""
    letter_spacing, spacing, board_z = settings["letter_spacing"], settings["spacing"], settings["board_z"]
    centre, origin = settings["centre"], settings["origin"]
    widths = [_line_width(line, glyphs, letter_spacing) * height for line in lines]
    block = max(widths)
    pitch = settings["line_spacing"] * height
    share = ALIGNMENTS.index(settings["align"]) / 2  # how much of a line's slack goes before it: 0, 1/2, 1
    if origin is not None:
        u0, v0 = _uv(origin, "the text's origin")
        left = u0 - share * block  # the block's left edge
    else:
        cu, cv = _uv(centre if centre is not None else (0.0, 0.0), "the text's centre")
        left = cu - block / 2
        v0 = cv + ((len(lines) - 1) * pitch - glyphs.cap_height * height) / 2
    letters = []
    for number, (line, width) in enumerate(zip(lines, widths)):
        u = left + share * (block - width)
        v = v0 - number * pitch
        for char in line:
            glyph = glyphs[char]
            if glyph.strokes:
                cell = glyph_strokes(glyph, spacing / height)
                uv = tuple(np.array([u, v]) + stroke * height for stroke in cell)
                letters.append(PlacedLetter(char, number, (u, v), uv, tuple(to_thesis(s, board_z) for s in uv)))
            u += (glyph.advance + letter_spacing) * height
    return letters


class TextDoesNotFit(ArmatureRLError):
    """Text out of the arm's reach; ``largest_height`` is the largest height that fits (0 if none)."""

    def __init__(self, message: str, largest_height: float, problem: str = ""):
        super().__init__(message)
        self.largest_height = largest_height
        self.problem = problem or message  # the message without its fix


def out_of_reach(layout: TextLayout, reach_fn: ReachFn, tolerance: float = 1.0) -> np.ndarray:
    """How far beyond ``tolerance`` each stroke point is from the nearest reachable hand
    position (0 where it is within reach), in the order of ``layout.points()``."""
    points = layout.points()
    distances = np.asarray(reach_fn(points), dtype=float)
    if distances.shape != (len(points),):
        raise ValueError(f"reach_fn returned shape {distances.shape} for {len(points)} points")
    return np.maximum(distances - tolerance, 0.0)


def check_reachable(layout: TextLayout, reach_fn: ReachFn, *, tolerance: float = 1.0,
                    reach: str = "the arm's reach", bound: ReachFn | None = None,
                    layout_at: Callable[[float], TextLayout] | None = None) -> None:
    """Refuse a layout with a stroke point more than ``tolerance`` from every reachable hand
    position. ``reach_fn(points (n, 3))`` gives each thesis point's distance to the nearest
    reachable one; ``reach`` names that region in the message. The message says how much room
    the text needs and the largest letter height, laid out the same way, that fits.  ``bound``, a
    cheap lower bound of ``reach_fn`` (the distance beyond the arm's length), refuses a height in the
    search for the largest before any point's IK.  ``layout_at(height)`` lays the text out as the
    caller will check it at that height (default `TextLayout.at_height`: the same stroke spacing),
    so the height suggested passes the caller's own check."""
    tolerance = float(tolerance)
    beyond = out_of_reach(layout, reach_fn, tolerance)
    if not beyond.any():
        return

    def fits(height: float) -> bool:
        # The points farthest from the block's middle first, in chunks, stopping at the first out of
        # reach: a height that does not fit costs a chunk, not every point's IK.
        points = (layout_at or layout.at_height)(height).points()
        if bound is not None and (np.asarray(bound(points), dtype=float) > tolerance).any():
            return False
        order = np.argsort(-np.linalg.norm(points - points.mean(axis=0), axis=1), kind="stable")
        for begin in range(0, len(order), CHUNK):
            if (np.asarray(reach_fn(points[order[begin:begin + CHUNK]]), dtype=float) > tolerance).any():
                return False
        return True

    width, tall = layout.size()
    needs = (f"{_shown(layout.text)} at height {layout.height:g} needs {width:.0f} x {tall:.0f} units; "
             f"{int(np.count_nonzero(beyond))} of its points are up to {beyond.max():.1f} units beyond {reach}")
    # Scaling about the anchor shrinks the text toward one point: bisect on the multiples of
    # HEIGHT_RESOLUTION between one that fits (0) and the given height, which does not.
    low, high = 0, math.ceil(layout.height / HEIGHT_RESOLUTION - 1e-9)
    while high - low > 1:
        middle = (low + high) // 2
        if fits(_height(middle)):
            low = middle
        else:
            high = middle
    largest = _height(low)
    if largest <= 0:
        raise TextDoesNotFit(f"{needs}: no letter height fits there; move the text within {reach}", 0.0, needs)
    raise TextDoesNotFit(f"{needs}: the largest height that fits is {largest:g}", largest, needs)


def fitting_suggestion(error: TextDoesNotFit, check: Callable[[float], None]) -> TextDoesNotFit:
    """``error`` (a word wider than the line, or a text out of reach) with a letter height that passes
    ``check`` (both): the height that fits the line may be out of reach, and is then checked for that
    too, so the height suggested fits the first time."""
    if error.largest_height <= 0:
        return error
    try:
        check(error.largest_height)
    except TextDoesNotFit as smaller:
        largest = smaller.largest_height
        fix = (f"the largest letter height that fits the line and the reach is {largest:g}, or give a wider line"
               if largest > 0 else
               "no height that fits the line is within the reach: move the text or give a wider line")
        return TextDoesNotFit(f"{error.problem}: {fix}", largest, error.problem)
    return error

