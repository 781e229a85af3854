"""Drawing a sketch: strokes given in 3-D (a curve, a Grease Pencil drawing, an SVG, a text
object's outlines) made a layout the writing job learns as it learns a text.

The strokes are projected onto the board along its normal (`sketch_geometry`), kept as drawn or
fitted to the reach (the largest size the arm reaches, up to the options' fit size, centred on the
options' centre), simplified (Ramer-Douglas-Peucker), cut where they turn back sharply and ordered
to shorten the pen-up travel.  Each stroke is one "letter" of the layout (its char ``SKETCH_CHAR``),
so the pen-up moves, the corridor learning, the record (figure kind "sketch"), the bake, the
traces and the exports are the text's.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Sequence

import numpy as np

from ..common.errors import ArmatureRLError
from ..common.presets import read_json_file
from ..common.values import is_real
from ..core.kinematics import reach_distances
from ..core.params import ParamSpec, spec_fields
from ..core.rig import Rig
from .sketch_geometry import Stroke, check_facing, closed_stroke, ordered, project, resampled, simplify, \
    split_sharp, travel
from .text_job import REACH_TOLERANCE, STROKE_SPACING, TEXT_SPECS, WritingJob
from .text_layout import LaidStrokes, PlacedLetter, to_thesis

SKETCH_CHAR = "~"  # the "letter" of each stroke in the record (a text never has it: no glyph draws it)
FITS = (("auto", "Auto", "as drawn where the arm reaches it, else fitted to the reach"),
        ("keep", "As Drawn", "where and as large as it is drawn; refused where the arm does not reach it"),
        ("reach", "Fit To Reach", "the largest size the arm reaches, up to the fit size, centred"))
_TEXT = {s.name: s for s in TEXT_SPECS}
SKETCH_SPECS: tuple[ParamSpec, ...] = (
    ParamSpec("fit", "Fit", "how the drawing is placed on the board", "choice", "auto", choices=FITS, cli="--fit"),
    ParamSpec("fit_size", "Fit Size", "the largest side of a fitted drawing, in thesis units (smaller where the arm "
              "does not reach that far)", "float", 80.0, 0.0, 1000.0, soft_minimum=10.0, soft_maximum=200.0,
              precision=3, cli="--fit-size", exclusive_minimum=True),
    replace(_TEXT["centre_u"], help="where a fitted drawing's middle is across the board (to the right is "
            "positive, as a viewer behind the character reads it)"),
    replace(_TEXT["centre_v"], help="where a fitted drawing's middle is up the board (0 is level with the shoulder)"),
    ParamSpec("simplify", "Simplify", "how far the simplified strokes may leave the drawn ones, in thesis units",
              "float", 0.25, 0.0, 10.0, soft_minimum=0.05, soft_maximum=2.0, precision=3, cli="--simplify",
              exclusive_minimum=True),
    ParamSpec("split_degrees", "Split Angle", "a stroke is cut where it turns by more than this (180 never)",
              "float", 150.0, 0.0, 180.0, soft_minimum=90.0, soft_maximum=180.0, precision=3, cli="--split-angle"),
    _TEXT["lift"],
)
# Source points above which a drawing is refused (what a scene's curve gives is far below this;
# 10,000 points are simplified, not refused).
MAX_SOURCE_POINTS = 200_000
# Strokes a drawing may have after simplifying and cutting: each costs a pen-up move and a landing.
MAX_STROKES = 200
REACH_CHECK_SPACING = 2.0  # the text's `REACH_SPACING`: the reach's edge is smooth
FIT_STEPS = 12  # bisections of the fitted scale (a 1/4096 of the size)


@spec_fields(SKETCH_SPECS)
class SketchOptions:
    """How a sketch is placed and drawn: a field per entry of SKETCH_SPECS, in its order and with its
    default (fit, fit_size, centre_u, centre_v, simplify, split_degrees, lift)."""

    def validate(self) -> "SketchOptions":
        return replace(self, **{s.name: s.check(getattr(self, s.name)) for s in SKETCH_SPECS})

    def to_dict(self) -> dict:
        return {s.name: getattr(self, s.name) for s in SKETCH_SPECS}


@dataclass(frozen=True, eq=False)
class SketchLayout(LaidStrokes):
    """A sketch on the board, shaped as a `TextLayout` for the writing job: one letter per stroke."""

    text: str  # the drawing's name
    height: float  # the pen-up rest's unit below the drawing (as a text's letter height)
    board_z: float
    letters: tuple[PlacedLetter, ...]
    closed: tuple[bool, ...]  # per stroke: it ends where it starts
    fitted: bool  # scaled and moved to the reach (else as drawn)
    scale: float  # board units per source unit
    note: str = ""  # what the placement did that the user did not ask for
    sources: tuple = field(default=(), repr=False)  # the projected, placed source strokes (m, 2)
    lines: tuple = ()

    def unit_name(self, index: int) -> str:
        """A stroke by its number: its letter is SKETCH_CHAR, which told a user nothing ("learning ~")."""
        return f"stroke {index + 1}"

    def unit_label(self, index: int) -> str:
        return f"stroke {index + 1} of {len(self.letters)}"

    def travel(self) -> float:
        """The pen-up travel in the board's plane between the strokes, in drawing order."""
        return travel([Stroke(letter.strokes_uv[0], False) for letter in self.letters])

    def definition(self, name: str, options: dict) -> dict:
        """The record's figure definition: kind "sketch"."""
        return {"name": name, "kind": "sketch", "strokes": len(self.letters), "closed": list(self.closed),
                "fitted": self.fitted, "scale": round(self.scale, 6), "size": [round(v, 3) for v in self.size()],
                "options": options}


def strokes_from_data(data: object, where: str = "the strokes") -> tuple[str, list[tuple[np.ndarray, bool]]]:
    """(name, [(points (m, 2 or 3), closed), ...]) from a strokes document:
    ``{"name": ..., "strokes": [{"points": [[x, y, z], ...], "closed": false}, ...]}``; points of three
    numbers are in the thesis frame, of two on the board as a viewer behind the character reads it."""
    if not isinstance(data, dict) or not isinstance(data.get("strokes"), list):
        raise ArmatureRLError(f"{where} must be an object with a list \"strokes\"")
    name = data.get("name", "sketch")
    if not isinstance(name, str) or not name.strip():
        raise ArmatureRLError(f"{where}: \"name\" must be a non-empty text")
    strokes = []
    for index, entry in enumerate(data["strokes"]):
        at = f"{where}: stroke {index + 1}"
        entry = entry if isinstance(entry, dict) else {"points": entry}
        points = entry.get("points")
        if (not isinstance(points, list) or not points or not all(isinstance(p, list) for p in points)
                or len({len(p) for p in points}) != 1 or len(points[0]) not in (2, 3)
                or not all(is_real(v) for p in points for v in p)):
            raise ArmatureRLError(f"{at} must have \"points\", a list of [x, y, z] (or board [u, v]) numbers")
        if not isinstance(entry.get("closed", False), bool):
            raise ArmatureRLError(f"{at}: \"closed\" must be true or false")
        strokes.append((np.asarray(points, dtype=float), entry.get("closed", False)))
    return name.strip(), strokes


def load_strokes(path: str) -> tuple[str, list[tuple[np.ndarray, bool]]]:
    """A strokes JSON file (`strokes_from_data`)."""
    return strokes_from_data(read_json_file(path), f"strokes file {path}")


def _on_board(sources: Sequence[tuple[np.ndarray, bool]]) -> list[Stroke]:
    """The source strokes projected onto the board (edge-on drawings and empty ones refused)."""
    if not sources:
        raise ArmatureRLError("the drawing is empty: it has no strokes")
    count = sum(len(points) for points, _ in sources)
    if count > MAX_SOURCE_POINTS:
        raise ArmatureRLError(f"the drawing has {count} points; at most {MAX_SOURCE_POINTS}: "
                              f"resample it with fewer points")
    check_facing([p for p, _ in sources if p.shape[1] == 3 and len(p)])
    strokes = [closed_stroke(project(p) if p.shape[1] == 3 else p, closed) for p, closed in sources if len(p)]
    strokes = [s for s in strokes if len(s.points) > 1]
    if not strokes:
        raise ArmatureRLError("the drawing is empty: no stroke has two distinct points")
    return strokes


def _reach_check(rig: Rig, board_z: float):
    """``far(uv) -> (count, worst)``: how many board points are more than `REACH_TOLERANCE` from where
    the hand can be, and by how much at most (a cheap bound on the arm's length first)."""
    def far(uv: np.ndarray) -> tuple[int, float]:
        points = to_thesis(uv, board_z)
        beyond = np.linalg.norm(points, axis=1) - rig.reach
        if (beyond > REACH_TOLERANCE).any():
            return int((beyond > REACH_TOLERANCE).sum()), float(beyond.max())
        distances = reach_distances(rig, points, enough=REACH_TOLERANCE) - REACH_TOLERANCE
        return int((distances > 0).sum()), float(max(distances.max(), 0.0))
    return far


def _placed(strokes: list[Stroke], options: SketchOptions, far, name: str) -> tuple[list[Stroke], bool, float, str]:
    """The strokes kept as drawn or fitted to the reach: (strokes, fitted, scale, note)."""
    every = np.concatenate([s.points for s in strokes])
    low, high = every.min(axis=0), every.max(axis=0)
    extent = float((high - low).max())
    check = [resampled(simplify(s.points, max(extent / 200, 1e-9)), max(REACH_CHECK_SPACING, extent / 20))
             for s in strokes]
    note = ""
    if options.fit != "reach":
        count, worst = far(np.concatenate(check))
        if count == 0:
            return strokes, False, 1.0, ""
        if options.fit == "keep":
            raise ArmatureRLError(f"{name!r} as drawn has {count} points up to {worst:.1f} units beyond the "
                                  f"arm's reach: move it within reach or fit it to the reach (fit 'reach')")
        note = f"{name!r} as drawn is up to {worst:.1f} units beyond the arm's reach: fitted to the reach"
    if extent <= 0:
        raise ArmatureRLError(f"{name!r} is a single point: nothing to draw")
    middle, centre = (low + high) / 2, np.array([options.centre_u, options.centre_v])
    largest = options.fit_size / extent

    def moved(points: np.ndarray, scale: float) -> np.ndarray:
        return centre + (points - middle) * scale

    sample = np.concatenate(check)
    if far(moved(sample, largest))[0]:
        lower, upper = 0.0, largest
        if far(moved(sample, 0.0))[0]:
            raise ArmatureRLError(f"the arm does not reach the centre ({options.centre_u:g}, {options.centre_v:g}) "
                                  f"the drawing is fitted around: move the centre within reach")
        for _ in range(FIT_STEPS):
            middle_scale = (lower + upper) / 2
            lower, upper = (lower, middle_scale) if far(moved(sample, middle_scale))[0] else (middle_scale, upper)
        largest = lower
        note = (note or f"{name!r} fitted to the reach") + f" at {largest * extent:.1f} units (fit size {options.fit_size:g} " \
                                                           f"does not fit there)"
    return [Stroke(moved(s.points, largest), s.closed) for s in strokes], True, largest, note


def plan_sketch(rig: Rig, name: str, sources: Sequence[tuple[np.ndarray, bool]],
                options: SketchOptions = SketchOptions()) -> SketchLayout:
    """The sketch's strokes on ``rig``'s board, placed, simplified, cut and ordered (see the module);
    bad drawings refused with a message saying why and what to do."""
    if rig.board_z is None:
        raise ArmatureRLError(f"rig {rig.id!r} has no board (board_z): it cannot draw")
    options = options.validate()
    strokes = _on_board(sources)
    strokes, fitted, scale, note = _placed(strokes, options, _reach_check(rig, rig.board_z), name)
    pieces = [piece for s in strokes
              for piece in split_sharp(Stroke(simplify(s.points, options.simplify), s.closed), options.split_degrees)]
    if len(pieces) > MAX_STROKES:
        raise ArmatureRLError(f"{name!r} has {len(pieces)} strokes after simplifying; at most {MAX_STROKES}: "
                              f"join strokes, or raise --simplify or --split-angle")
    every = np.concatenate([s.points for s in pieces])
    # Begun at the top left, as a text is (the hand starts there as for a text's first letter).
    pieces = ordered(pieces, (every[:, 0].min(), every[:, 1].max()))
    board_z = float(rig.board_z)
    letters = []
    for index, piece in enumerate(pieces):
        dense = resampled(piece.points, STROKE_SPACING)
        letters.append(PlacedLetter(SKETCH_CHAR, 0, tuple(float(v) for v in dense[0]), (dense,),
                                    (to_thesis(dense, board_z),)))
    width, tall = np.ptp(every, axis=0)
    return SketchLayout(name, float(min(max(width, tall) / 5, 20.0)), board_z, tuple(letters),
                        tuple(bool(np.linalg.norm(p.points[0] - p.points[-1]) <= 1e-9) for p in pieces), fitted, float(scale), note,
                        tuple(s.points for s in strokes))


def draw_sketch(world, layout: SketchLayout, params, seed: int = 0, options: SketchOptions = SketchOptions(),
                cache: dict | None = None, progress=None):
    """Learn ``layout`` (from `plan_sketch`) to the end, as `text_job.write_text` learns a text."""
    job = WritingJob(world, layout, params, seed, options.lift, cache, options.to_dict())
    job.run(progress)
    return job.result
