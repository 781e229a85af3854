"""Writing text on the board (the thesis's long-term goal, sec. 7.2.2), pen down and pen up.

A text laid out by `text_layout` is a list of strokes, each drawn pen down
in one go.  Every stroke is learned as a figure is (the same Q-learning and
sec. 6.2 chaining: with `fine`'s corridor method, a coarse pass, then the
corridor around it); between two strokes the hand lifts off the board and
comes back with three reach tasks (sec. 5.3), pen up: to a point ``lift``
units in front of the last stroke's end, across to the point as far in
front of the next stroke's start, and down onto the pose the next stroke
starts from (its posture in the reward, so the stroke begins where its
corridor does).  The pen state is part of the result: one flag per pose,
True while the hand draws.  A segment already learned from the same start
to the same goal with the same settings is reused (`LearningJob`'s cache).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from typing import NamedTuple

import numpy as np

from ..common.errors import ArmatureRLError
from ..drawing.figures import stroke_figure
from ..drawing.fine import Corridor, build_corridor
from .glyphs import DEFAULT_GLYPH_SET, glyph_set
from ..drawing.job import LearningJob
from ..drawing.tasks import Prepared, Task
from ..core.kinematics import reach_distances, solve_ik
from ..core.params import LearningParams, ParamSpec, spec_fields
from .pen_up import TRAVEL_SPACING, PenUp
from ..core.rig import Rig
from .text_layout import TextDoesNotFit, TextLayout, check_reachable, fitting_suggestion, layout_text
from ..core.world import Goal, GridWorld

# The text's options, one source for the command line, the panel's properties and `TextOptions`.
TEXT_SPECS: tuple[ParamSpec, ...] = (
    ParamSpec("letter_height", "Letter Height", "height of a capital letter on the board, in thesis units", "float",
              20.0, 0.0, 1000.0, soft_minimum=5.0, soft_maximum=60.0, precision=3, cli="--letter-height",
              exclusive_minimum=True),
    ParamSpec("centre_u", "Centre Across", "where the text's middle is across the board, as a viewer behind "
              "the character reads it (to the right is positive; 0 is in front of the shoulder)", "float",
              0.0, -1e4, 1e4, soft_minimum=-100.0, soft_maximum=100.0, precision=3, cli="--centre-across"),
    ParamSpec("centre_v", "Centre Up", "where the text's middle is up the board (0 is level with the shoulder)",
              "float", -30.0, -1e4, 1e4, soft_minimum=-100.0, soft_maximum=100.0, precision=3, cli="--centre-up"),
    ParamSpec("max_width", "Line Width", "lines longer than this break between words, in thesis units",
              "float", 110.0, 0.0, 1e5, soft_minimum=20.0, soft_maximum=250.0, precision=3, cli="--line-width",
              exclusive_minimum=True),
    ParamSpec("align", "Align", "how the lines are aligned", "choice", "centre",
              choices=(("left", "Left", "lines start at the block's left edge"),
                       ("centre", "Centre", "lines are centred"),
                       ("right", "Right", "lines end at the block's right edge")), cli="--align"),
    ParamSpec("line_spacing", "Line Spacing", "baseline to baseline, in letter heights", "float", 1.6,
              0.0, 10.0, soft_minimum=1.0, soft_maximum=3.0, precision=3, cli="--line-spacing",
              exclusive_minimum=True),
    ParamSpec("letter_spacing", "Letter Spacing", "added after each letter, in letter heights", "float", 0.0,
              -0.5, 5.0, soft_minimum=0.0, soft_maximum=1.0, precision=3, cli="--letter-spacing"),
    ParamSpec("lift", "Pen Lift", "how far in front of the board the hand moves between strokes, in thesis "
              "units (more than the contact distance)", "float", 8.0, 0.0, 60.0, soft_minimum=2.0,
              soft_maximum=20.0, precision=3, cli="--lift", exclusive_minimum=True),
)
_TEXT_BY_NAME = {s.name: s for s in TEXT_SPECS}


@spec_fields(TEXT_SPECS)
class TextOptions:
    """How a text is laid out and written: a field per entry of TEXT_SPECS, in its order and with its
    default (letter_height, centre_u, centre_v, max_width, align, line_spacing, letter_spacing, lift),
    then the glyph set."""

    glyphs: str = DEFAULT_GLYPH_SET

    def validate(self) -> "TextOptions":
        return replace(self, **{s.name: s.check(getattr(self, s.name)) for s in TEXT_SPECS})

    def to_dict(self) -> dict:
        return {s.name: getattr(self, s.name) for s in TEXT_SPECS} | {"glyphs": self.glyphs}


# Stroke points are checked for reach every REACH_SPACING units (a letter is far larger than that).
REACH_SPACING = 2.0
# A stroke point this far from where the hand can be (beyond the grid's own limit) is refused.
REACH_TOLERANCE = 1.0
# Where the layout's strokes are sampled (the ideal strokes the metrics measure against).
STROKE_SPACING = 0.25


def plan_text(rig: Rig, text: str, options: TextOptions = TextOptions()) -> TextLayout:
    """The text laid out on ``rig``'s board by ``options``, refused before any learning where a
    stroke point is out of the arm's reach (the message says how much room the text needs and the
    largest letter height that fits)."""
    if rig.board_z is None:
        raise ArmatureRLError(f"rig {rig.id!r} has no board (board_z): it cannot write")
    options = options.validate()
    settings = dict(centre=(options.centre_u, options.centre_v), line_spacing=options.line_spacing,
                    letter_spacing=options.letter_spacing, align=options.align, max_width=options.max_width,
                    board_z=rig.board_z)
    glyphs = glyph_set(options.glyphs)

    def coarse(height: float) -> TextLayout:
        # Checked every REACH_SPACING units, or a tenth of the letter height on large letters (the reach's
        # edge is smooth; the learning job checks every vertex again on its own grid).
        return layout_text(text, glyphs, height, spacing=max(REACH_SPACING, height / 10), **settings)

    def check(height: float) -> None:
        # No hand is farther from the shoulder (the origin) than the rig's reach: a cheap refusal first.
        check_reachable(coarse(height), lambda points: reach_distances(rig, points, enough=REACH_TOLERANCE),
                        tolerance=REACH_TOLERANCE, reach=f"the reach of rig {rig.id!r}",
                        bound=lambda points: np.linalg.norm(points, axis=1) - rig.reach, layout_at=coarse)

    try:
        check(options.letter_height)
    except TextDoesNotFit as error:
        raise fitting_suggestion(error, check) from None
    return layout_text(text, glyphs, options.letter_height, spacing=STROKE_SPACING, **settings)


LIFT = _TEXT_BY_NAME["lift"].default
LANDING_RETRIES = 3  # a landing that misses is learned again with other seeds this many times at most
# A stroke's coarse pass (it only fixes the arm's configuration along the stroke): a vertex about
# every 10 units, each within 8 of a 10 degree pose (the 10 degree grid leaves holes of over 6
# units on parts of the board the 1 degree grid covers).
COARSE_SPACING = 10.0
COARSE_TOLERANCE = 8.0
TRAVEL_STEP_CAP = 400
# A stroke after the first starts from the coarse pose nearest, in joint space, to where the last one
# ended, among those whose hand is within START_SLACK units of the nearest one's distance to its start.
START_SLACK = 3.0
REST_BELOW = 1.0  # letter heights below the text where the hand ends
class StrokeWorld(NamedTuple):
    """What a stroke is learned on: the world (its corridor's, with `fine`), the state it starts
    from, its goals in order, and the cache key's tail (``where``) that keeps its segments apart."""

    world: GridWorld
    start: int
    goals: object  # `fine.Goals` in a corridor, else the vertices after the first
    where: tuple
    corridor: Corridor | None = None  # with `fine`: the corridor, for its second ways (`LearningJob._chain_corridor`)


class Landed(NamedTuple):
    """What `WritingJob._land` did: the landing's segments, how many came from the cache, its goal, and
    the stroke's corridor, first pose and cache key's tail (another's where the landing was re-seeded)."""

    segments: list
    reused: int
    goal: Goal
    corridor: "Corridor | None"
    start: int
    where: tuple


@dataclass
class WritingResult:
    """A learned text: its segments in order, each with its pen state and letter."""

    layout: TextLayout
    params: LearningParams
    seed: int
    start_state: int
    world: GridWorld
    segments: list = field(default_factory=list)
    pen: list = field(default_factory=list)  # per segment: True while drawing a stroke
    letters: list = field(default_factory=list)  # per segment: the letter's index in the layout
    goals: list = field(default_factory=list)  # per segment: its goal point
    # Per segment: whether the text needs it reached.  A stroke's and a landing's do; a pen-up move's
    # waypoints in front of the board (and the move below the text) guide the hand and may be missed.
    required: list = field(default_factory=list)
    seconds: float = 0.0
    reused: int = 0
    options: dict = field(default_factory=dict)  # the TextOptions it was written with
    # Why a corridor (a stroke's, a pen-up move's or a landing's) did not join its start to its goals.
    corridor_notes: list = field(default_factory=list)

    @property
    def actions(self) -> str:
        return "".join(s.actions for s in self.segments)

    @property
    def complete(self) -> bool:
        return all(s.reached for s, needed in zip(self.segments, self.required) if needed)


class WritingJob(LearningJob):
    """Learn a text stroke by stroke with pen-up moves between; sliceable like any `LearningJob`."""

    def __init__(self, world: GridWorld, layout: TextLayout, params: LearningParams, seed: int = 0,
                 lift: float = LIFT, cache: dict | None = None, options: dict | None = None):
        if world.rig.board_z is None:
            raise ArmatureRLError(f"rig {world.rig.id!r} has no board (board_z): it cannot write")
        if not layout.letters:
            raise ArmatureRLError("the text has nothing to write (only spaces)")
        if not lift > params.contact:
            raise ArmatureRLError(f"the pen-up lift {lift:g} must be more than the contact distance "
                                  f"{params.contact:g}, or the chalk would touch the board between strokes")
        strokes, self.stroke_letters = [], []
        for index, letter in enumerate(layout.letters):
            for number, points in enumerate(letter.strokes):
                # The coarse pass chains a vertex about every COARSE_SPACING units; the job
                # then takes the stroke's own points, every `vertex_spacing`, as its vertices.
                strokes.append(stroke_figure(f"{letter.char}{index + 1}.{number + 1}", points, COARSE_SPACING))
                self.stroke_letters.append(index)
        super().__init__(world, [Task(f) for f in strokes], params, seed, cache,
                         coarse_tolerance=COARSE_TOLERANCE)
        self.layout, self.lift = layout, float(lift)
        self._stroke_paths = [np.asarray(f.definition["path"], dtype=float)[:, :2] for f in strokes]
        self.options = dict(options or {})
        # Pen-up moves: the stroke's own learner, with steps enough to cross the board.
        self.travel_params = replace(params, method="direct", slack=None, step_cap=TRAVEL_STEP_CAP).validate()
        self.pen_up = PenUp(world, self.params, self.travel_params, self.lift)
        # Each pen-up move: a goal every TRAVEL_SPACING in front of the board, and the landing.
        for before, after in zip(strokes[:-1], strokes[1:]):
            gap = np.linalg.norm(np.subtract(after.definition["path"][0], before.definition["path"][-1]))
            self.total_segments += int(np.ceil(gap / TRAVEL_SPACING)) + 3
        self.total_segments += 4  # the last move, below the text (about)
        self.result: WritingResult | None = None
        self._all_hands: dict = {}
        self._notes: list[str] = []
        self.current_figure = layout.text

    def _note(self, what: str, search) -> None:
        if not search.connected:
            self._notes.append(f"{what}: {search.reason}")

    def _run(self):
        began = time.perf_counter()
        result = None
        for stroke, prepared in enumerate(self._prepared):
            if not self.started or self.stroke_letters[stroke] != self.stroke_letters[stroke - 1]:
                self.current_figure = self.layout.unit_name(self.stroke_letters[stroke])
                self.started.append(self.layout.unit_label(self.stroke_letters[stroke]))
            pose = None if result is None or not result.segments else self.world.pose(result.segments[-1].end_state)
            world, start, goals, where, corridor = yield from self._stroke_world(prepared, pose)
            if result is None:
                result = WritingResult(self.layout, self.params, self.seed, start, self.world,
                                       options=self.options)
                state = start
            else:
                end = result.segments[-1].end_state if result.segments else result.start_state
                around = (self._stroke_paths[stroke - 1], self._stroke_paths[stroke])
                travel_world, travel, search = self.pen_up.travel(end, start, around)
                self._note(f"the pen-up move to {self.current_figure!r}", search)
                yield
                segments, reused, _ = yield from self._chain(travel_world, self.travel_params, end, travel, ("travel",))
                self._extend(result, segments, travel, False, self.stroke_letters[stroke], reused, required=False)
                above = segments[-1].end_state
                landed = yield from self._land(prepared, above, start, around, corridor, where)
                segments, reused, landing, corridor, start, where = landed
                self._extend(result, segments, [landing], False, self.stroke_letters[stroke], reused)
                state = segments[-1].end_state
                # The landing missed the stroke's first pose: the stroke starts from it (a corridor
                # gets it as one of its states; a world without walls has it already).
                if corridor is not None:
                    corridor = corridor.including(state)
            if corridor is not None:
                segments, reused, _ = yield from self._chain_corridor(corridor, self.params, state, where,
                                                                      prepared.original, prepared.vertices)
            else:
                segments, reused, _ = yield from self._chain(world, self.params, state, goals, where)
            self._extend(result, segments, goals, True, self.stroke_letters[stroke], reused)
        # Done: the hand lifts off the last stroke and moves, pen up, below the text's first letter,
        # so the arm does not hide the end of the text.
        end = result.segments[-1].end_state if result.segments else result.start_state
        rest = self._rest_state(end)
        rest_world, rest_goals, search = self.pen_up.travel(end, rest, (self._stroke_paths[-1],))
        self._note(f"the pen-up move to {self.current_figure!r}", search)
        yield
        segments, reused, _ = yield from self._chain(rest_world, self.travel_params, end, rest_goals, ("travel",))
        self._extend(result, segments, rest_goals, False, self.stroke_letters[-1], reused, required=False)
        result.seconds = time.perf_counter() - began
        result.corridor_notes = list(self._notes)
        self.result = result
        self.results = [result]
        yield

    def _land(self, prepared: Prepared, above: int, start: int, around: tuple, corridor, where: tuple):
        """The landing from ``above`` (in front of the board) onto the stroke's first pose ``start``,
        with its second ways; a `Landed` (the stroke's corridor, start and cache key may change).

        Where the landing's corridor does not join the hand to the stroke's first pose, or the landing
        still misses after its retries, the pen-up move ended in another configuration of a redundant
        arm (the metarig's H: its crossbar): the stroke's reference is solved again from the pose the
        hand is in (once), and the hand lands on that corridor's first pose instead."""
        landing_world, (landing,), search = self.pen_up.landing(above, start, around)
        resolved = moved = None
        if not search.connected and corridor is not None:
            resolved = self._resolved_corridor(prepared.original, prepared.vertices, above, include=False)
            moved = self.pen_up.landing(above, resolved.start_state, around) if resolved is not None else None
            if moved is not None and moved.search.connected:
                corridor, start, where = resolved, resolved.start_state, where + ("resolved",)
                landing_world, (landing,), search = moved
                resolved = None  # taken: no second try of it below
        self._note(f"the landing on {self.current_figure!r}", search)
        yield
        segments, reused, _ = yield from self._chain(landing_world, self.travel_params, above, [landing],
                                                     ("landing",))
        # A landing that misses (a stroke begun off its corridor is stranded): learned again with
        # other seeds, the nearest kept.
        for variant in range(1, LANDING_RETRIES + 1):
            if segments[-1].reached:
                break
            again, cached = yield from self._learn(landing_world, self.travel_params, above, landing,
                                                   variant, ("landing",))
            reused += cached
            if again.reached or again.error < segments[-1].error:
                segments = [again]
        if not segments[-1].reached and corridor is not None and "resolved" not in where:
            if moved is None:
                resolved = self._resolved_corridor(prepared.original, prepared.vertices, above, include=False)
                moved = self.pen_up.landing(above, resolved.start_state, around) if resolved is not None else None
            if resolved is not None and moved is not None and moved.search.connected:
                again, cached = yield from self._learn(moved.world, self.travel_params, above,
                                                       moved.goals[0], 0, ("landing", "resolved"))
                reused += cached
                if again.reached:
                    segments, landing = [again], moved.goals[0]
                    corridor, start, where = resolved, resolved.start_state, where + ("resolved",)
        return Landed(segments, reused, landing, corridor, start, where)

    def _rest_state(self, end: int) -> int:
        """Where the hand ends: on the board `REST_BELOW` letter heights below the text's lowest ink,
        under its first letter (toward the shoulder for a text read left to right), or nearer the
        shoulder where the arm does not reach that far; its pose by IK from the pose at ``end`` (the
        last stroke's end, pulled toward it), so the arm keeps its configuration on the way there."""
        rig = self.world.rig
        u0, v0, _u1, _v1 = self.layout.bounds()
        height = self.layout.height
        wanted = np.array([-(u0 + 0.5 * height), v0 - REST_BELOW * height, rig.board_z])
        here = np.asarray(self.world.pose(end), dtype=float)[None]
        state = end
        for shrink in np.linspace(1.0, 0.0, 6):  # toward the shoulder until the arm reaches it
            pose, left = solve_ik(rig, (wanted * [shrink, shrink, 1.0])[None], here, posture=here)
            state = rig.state_of_pose(tuple(float(v) for v in rig.snap(pose[0])))
            if left[0] <= START_SLACK:
                return state
        return state

    def _start_near(self, world: GridWorld, point: np.ndarray, pose) -> int:
        """The state a stroke starts from: the grid pose nearest ``point``, or, after the first
        stroke (``pose``, where the last one ended), of the poses whose hand is within
        `START_SLACK` of that nearest one's distance, the one nearest ``pose`` in joint space:
        the arm keeps its configuration from letter to letter (the pen-up move stays short)."""
        state, limit = world.nearest_state(point)
        if pose is None:
            return state
        if world.limits_estimated:  # a fine grid, too large to search whole: its nearest pose, as a figure
            return state
        if id(world) not in self._all_hands:  # the coarse grid (or a small one), searched whole once
            self._all_hands[id(world)] = (world.rig.hand_positions(), world.rig.all_poses())
        hands, poses = self._all_hands[id(world)]
        near = np.flatnonzero(np.linalg.norm(hands - point, axis=1) <= limit + START_SLACK)
        return int(near[np.argmin(np.abs(poses[near] - np.asarray(pose, dtype=float)).sum(axis=1))])

    def _stroke_world(self, stroke: Prepared, pose=None):
        """The world, start state and goals a stroke is learned on, and its corridor with `fine`;
        ``pose`` is where the previous stroke ended (None for the first)."""
        if not self.corridor:
            world = self.world
            return StrokeWorld(world, self._start_near(world, stroke.vertices[0], pose), stroke.vertices[1:], ())
        start = self._start_near(self.coarse_world, stroke.own[0], pose)
        anchors, reference = yield from self._anchored_reference(stroke.original, stroke.vertices, stroke.own, start)
        corridor = build_corridor(self.world, stroke.original, stroke.vertices, anchors, self.params, reference)
        self._note(f"stroke {stroke.task.figure.name}", corridor.search)
        return StrokeWorld(corridor.world, corridor.start_state, corridor.goals, (stroke.task.figure.name,), corridor)

    @staticmethod
    def _extend(result: WritingResult, segments: list, goals, pen: bool, letter: int, reused: int,
                required: bool = True) -> None:
        for segment, goal in zip(segments, goals):
            result.segments.append(segment)
            result.required.append(required)
            result.pen.append(pen)
            result.letters.append(letter)
            result.goals.append(tuple(goal.point if isinstance(goal, Goal) else goal))
        result.reused += reused


def write_text(world: GridWorld, layout: TextLayout, params: LearningParams, seed: int = 0,
               options: TextOptions = TextOptions(), cache: dict | None = None, progress=None) -> WritingResult:
    """Learn ``layout`` (from `plan_text`) to the end; ``progress`` as for `LearningJob.run`."""
    job = WritingJob(world, layout, params, seed, options.lift, cache, options.to_dict())
    job.run(progress)
    return job.result

