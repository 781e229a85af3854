"""What a learning job is given and what it gives back: a figure to learn (`Task`), as the job
prepares it (`Prepared`), a chain of learned segments (`Chained`) and a learned figure (`FigureResult`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..common.errors import ArmatureRLError
from .figures import Figure
from ..core.params import LearningParams


@dataclass
class FigureResult:
    """One learned figure: its segments in order and what they cost."""

    figure: Figure
    vertices: np.ndarray
    params: LearningParams
    seed: int
    start_state: int
    segments: list
    grid_limits: list
    seconds: float = 0.0
    reused: int = 0
    backtracks: int = 0
    # Where grid_limits come from: "grid" (every pose searched), "estimate"
    # (IK on a fine grid: an upper bound) or "corridor" (the nearest corridor state).
    limits_source: str = "grid"
    corridor_states: int | None = None
    # Why the corridor does not join the start to every vertex (None when it does, or without one).
    corridor_note: str | None = None

    @property
    def actions(self) -> str:
        """The figure's action string: its segments' strings joined."""
        return "".join(s.actions for s in self.segments)

    @property
    def vertex_errors(self) -> list:
        """Per vertex, how far the hand is from it when it should be there."""
        first = self.grid_limits[0]
        return [first] + [s.error for s in self.segments]

    @property
    def complete(self) -> bool:
        return all(s.reached for s in self.segments)


@dataclass(frozen=True)
class Task:
    """One figure to learn.

    A figure on the board starts at the grid pose nearest its first vertex
    (``start_state`` None).  A task may instead give ``start_state`` and
    ``goals``, its vertices as 3D points in the thesis frame (a reach task:
    the start's hand, then the goal), which need no board.
    """

    figure: Figure
    start_state: int | None = None
    goals: tuple | None = None  # ((x, y, z), ...) in the thesis frame

    def vertices(self, board_z: float | None) -> np.ndarray:
        """The task's vertices in the thesis frame, (n, 3)."""
        if self.goals is not None:
            return np.asarray(self.goals, dtype=float)
        if board_z is None:
            raise ArmatureRLError(f"figure {self.figure.name!r} is drawn on a board, and the rig has none "
                                  f"(board_z); it learns reach tasks only")
        return self.figure.vertices(board_z)


class Prepared(NamedTuple):
    """A task as the job learns it: the figure as given (``original``, before the vertex spacing),
    the vertices learned (``vertices``: the fine grid's, every `vertex_spacing`), the vertices the
    reach was checked at (``own``: the coarse pass's own under the corridor method, else
    ``vertices``) and their grid limits."""

    task: Task
    original: Figure
    vertices: np.ndarray
    own: np.ndarray
    limits: list


class Chained(NamedTuple):
    """What `SegmentChaining._chain` (`chaining`) learned: the segments in order, how many came from the cache, and
    how many backtracks it took."""

    segments: list
    reused: int
    backtracks: int
