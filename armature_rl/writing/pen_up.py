"""A written text's pen-up geometry: the move from one stroke's end to above the next, and the landing.

Between two strokes the hand lifts ``lift`` units in front of the board, crosses to above the
next stroke's start, and comes down onto the pose that stroke begins at.  Each move is learned
in a corridor (`corridor`) of grid states around a joint-space path: every state's tip off the
board, except near the strokes' ends, where it may touch within the contact distance and near
a stroke (so a touch is never stray chalk).  `writing.WritingJob` learns the moves; this module
only says where they may go and what their goals are.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..core.corridor import Attempt, CorridorSearch, Region, attempts_of, box_states, connected_corridor, filled
from ..drawing.chalk import distances_to_segments
from ..core.kinematics import solve_ik
from ..core.params import LearningParams
from ..core.world import Goal, GridWorld

HOVER_RADIUS = 2.0  # how near a pen-up point the hand must come: it only has to be off the board
LANDING_RADIUS = 0.05  # the landing ends on the pose the next stroke starts from
TRAVEL_SPACING = 10.0  # thesis units between the IK points of a pen-up move across the board
TRAVEL_WIDTH = 2  # grid steps per joint around a pen-up move's joint-space path
TRAVEL_TOUCHING = 1.0
# A pen-up move touches the board only this near a stroke in the board's plane, inside the text
# metrics' `text_record.STRAY_DISTANCE` (1.5) with room for the path between two grid poses.
TOUCH_NEAR_STROKE = 1.3
NEAR_BOARD_MARGIN = 1.0
# The corridors of a pen-up move tried in turn, (touching, width), until one is connected.
SEARCH_ORDER = tuple((touching, width) for touching in (TRAVEL_TOUCHING, 1.5, 3.0)
                     for width in range(TRAVEL_WIDTH, TRAVEL_WIDTH + 3))
# A pen-up move's posture weight when the learning has none of its own (the direct method): it needs
# one to go downhill in joint space along its corridor.
TRAVEL_POSTURE_WEIGHT = 1.0


def travel_posture_weight(params: LearningParams) -> float:
    """The posture weight of pen-up moves and landings: the learning's own under the corridor method,
    where it is a setting (an explicit 0 there is no posture term), else `TRAVEL_POSTURE_WEIGHT`."""
    return params.posture_weight if params.method == "corridor" else TRAVEL_POSTURE_WEIGHT


class PenUpMove(NamedTuple):
    """What a pen-up move (or a landing) is learned on: its corridor's world, its goals in order, and
    the corridor search (whose reason says why it is not connected, where it is not)."""

    world: GridWorld
    goals: list
    search: CorridorSearch


@dataclass(frozen=True)
class PenUp:
    """The pen-up moves of a text on ``world``: ``params`` the strokes' learning (its contact distance
    and posture weight), ``travel_params`` the moves' own, ``lift`` how far in front of the board."""

    world: GridWorld
    params: LearningParams
    travel_params: LearningParams
    lift: float

    def travel(self, end: int, start: int, strokes: tuple) -> PenUpMove:
        """The pen-up move from the state ``end`` (a stroke's last) to above ``start`` (the next one's
        first).  Up to ``lift`` in front of the board, and across: the poses of the points in front
        come from IK seeded by the two strokes' poses; the move is learned in a corridor of the grid
        states around the joint-space path through them, each goal's pose in its reward."""
        world, rig = self.world, self.world.rig
        first, last = np.asarray(world.pose(end), dtype=float), np.asarray(world.pose(start), dtype=float)
        above = np.array([world.hand(end), world.hand(start)], dtype=float)
        above[:, 2] = rig.board_z - self.lift
        # Points in front of the board from above the one end to above the other, every TRAVEL_SPACING:
        # their poses (IK, seeded and pulled along the way from one stroke's pose to the other's)
        # keep the joint-space path off the board on a long move across it.
        count = max(int(np.ceil(np.linalg.norm(above[1] - above[0]) / TRAVEL_SPACING)), 1) + 1
        fractions = np.linspace(0.0, 1.0, count)[:, None]
        targets = above[0] + fractions * (above[1] - above[0])
        pulls = first + fractions * (last - first)
        # Each from its neighbour, for a continuous path: from the stroke that ends to the middle,
        # and from the stroke that begins back to the middle, so both ends keep their configuration.
        # The two walks are solved side by side, a point of each per IK call: each row of a call is
        # its own solve (the same numbers as alone, tested), in half the calls, whose numpy overhead
        # per iteration is what a one-point solve costs.
        lifted = np.empty((count, len(first)))
        half = (count + 1) // 2
        forward, backward = list(range(half)), list(range(count - 1, half - 1, -1))
        seeds = np.array([first, last])
        for step, k in enumerate(forward):
            rows = [k] + backward[step:step + 1]
            poses, _ = solve_ik(rig, targets[rows], seeds[:len(rows)], posture=pulls[rows])
            lifted[rows] = seeds = poses
        path = filled(np.vstack([first, lifted, last]), rig.steps)
        # The strictest corridor that joins the stroke's end to the last point in front of the board:
        # wider where the path is disconnected, and, where lifting off needs it, touching a little
        # farther from the stroke's end.
        ends = (np.asarray(world.hand(end)), np.asarray(world.hand(start)))
        search = connected_corridor(world, attempts_of(SEARCH_ORDER, lambda touching, width: Attempt(
            self.off_board(box_states(world, path, width), ends, touching, strokes), _try_label(width, touching),
            keep=(start,))), end, [Region(tuple(targets[-1]), HOVER_RADIUS, name="the point above the next stroke")])
        # Chained as a figure's vertices are: every point in front of the board a goal (its pose in the
        # reward, so the way there is downhill in joint space along the corridor).  The landing is
        # learned on its own (`landing`), from wherever the last of them was reached.
        weight = travel_posture_weight(self.params)
        goals = [Goal(search.world, target, self.travel_params, radius=HOVER_RADIUS, posture=(pose, weight))
                 for target, pose in zip(targets, lifted)]
        return PenUpMove(search.world, goals, search)

    def landing(self, state: int, start: int, strokes: tuple) -> PenUpMove:
        """The move down from ``state`` (in front of the board, above the next stroke) onto ``start``,
        the pose the stroke begins at (one goal).  It is learned in a box of grid states around the
        joint-space line between the two poses, every state's tip off the board but within
        `TRAVEL_TOUCHING` of the start (and there no deeper than the contact distance), with the
        start's pose in the reward."""
        world = self.world
        path = filled(np.array([world.pose(state), world.pose(start)], dtype=float), world.rig.steps)
        # Off the board until it is over the stroke's start (near it, never into the board).
        ends = (np.asarray(world.hand(start)),)
        search = connected_corridor(world, attempts_of(SEARCH_ORDER, lambda touching, width: Attempt(
            self.off_board(box_states(world, path, width - 1), ends, touching, strokes),
            _try_label(width - 1, touching),
            keep=(start,))), state, [Region(world.hand(start), 0.0, state=start, name="the stroke's first pose")])
        weight = travel_posture_weight(self.params)
        goal = Goal(search.world, world.hand(start), self.travel_params, radius=LANDING_RADIUS,
                    posture=(np.asarray(world.pose(start), dtype=float), weight))
        return PenUpMove(search.world, [goal], search)

    def off_board(self, candidates: np.ndarray, ends: tuple, touching: float, strokes: tuple) -> np.ndarray:
        """The candidates a pen-up move may pass: off the board (the pen is up), or, in the board's
        plane, within ``touching`` of one of ``ends`` (where a stroke ends or begins) and within
        `TOUCH_NEAR_STROKE` of one of ``strokes`` (so a touch is never stray chalk); never deeper than
        the contact distance.  A pose less than `NEAR_BOARD_MARGIN` in front of the contact band counts
        as touching: the tip's way from it to a touching pose crosses the band in between."""
        hands = self.world.hands_of(candidates)
        # In the board's plane: a pose above a stroke's end, on its way down, is near it.
        near = np.min([np.linalg.norm(hands[:, :2] - np.asarray(point)[:2], axis=1) for point in ends], axis=0)
        offset = hands[:, 2] - self.world.rig.board_z
        contact = self.params.contact
        touches = (offset <= contact) & (offset >= -(contact + NEAR_BOARD_MARGIN)) & (near <= touching)
        if touches.any():
            to_strokes = np.min([distances_to_segments(hands[touches, :2], line[:-1], line[1:]) if len(line) > 1
                                 else np.linalg.norm(hands[touches, :2] - line[0], axis=1) for line in strokes], axis=0)
            touches[touches] = to_strokes <= TOUCH_NEAR_STROKE
        return candidates[(offset < -(contact + NEAR_BOARD_MARGIN)) | touches]


def _try_label(width: int, touching: float) -> str:
    return f"{width} grid steps per joint, touching the board within {touching:g} of the stroke's ends"
