"""What a learning run may hold, checked before any work: the states a direct run may visit and
the memory they would take (`check_budget`), and whether every vertex of a figure is in reach of
the grid (`check_reachable`).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ..common.errors import ArmatureRLError
from ..core.params import LearningParams
from ..core.state_tables import EAGER_TILE_STEPS
from ..core.world import GridWorld

# What a direct run may hold: the states it can visit (each segment enters at
# most its transitions; the hands are kept per block of `world.tile_steps` steps)
# at about `BYTES_PER_VISITED_STATE` bytes each (measured: 162 MiB peak for
# the 5 degree tuned alphabet, 555,672 states kept: about 230 bytes each).
MEMORY_BUDGET_BYTES = 4 * 2**30
BYTES_PER_VISITED_STATE = 300
# On narrow blocks (fewer than `state_tables.EAGER_TILE_STEPS` steps per joint: chains of six to eight
# joints) the learner meets a new block of hands every few steps and keeps it: measured 1.0 to
# 1.45 KB above the imports per transition taken on bench/rigs/arm7.json's figures with tuned, so
# `BLOCK_BYTES_PER_VISITED_STATE` more per visited state; but the blocks never hold more than the
# grid, at about `BYTES_PER_BLOCK_STATE` each (a hand, a state number, a goal's numbers).
BLOCK_BYTES_PER_VISITED_STATE = 1200
BYTES_PER_BLOCK_STATE = 50
# What a corridor state holds (its hand, its place in the walls and its goal numbers: `fine`).
BYTES_PER_CORRIDOR_STATE = 200


def vertex_grid_limits(world: GridWorld, vertices: np.ndarray) -> list:
    """Distance from each vertex to the nearest grid pose's hand (an estimate on fine
    grids: `GridWorld.limits_estimated`)."""
    return world.grid_limits(vertices)[1]


def check_reachable(world: GridWorld, figure_name: str, vertices: np.ndarray,
                    limits: Sequence[float], tolerance: float, first_number: int = 1) -> None:
    """Refuse a vertex whose nearest grid pose is farther than ``tolerance``."""
    for k, (vertex, limit) in enumerate(zip(vertices, limits), start=first_number):
        if limit > tolerance:
            shown = ", ".join(f"{c:g}" for c in np.round(vertex, 3))
            raise ArmatureRLError(
                f"figure {figure_name!r} vertex {k} ({shown}) is out of reach: the nearest grid pose "
                f"puts the hand {limit:.2f} away, over the tolerance {tolerance:g} "
                f"(rig {world.rig.id!r} reaches {world.rig.reach:g} from the shoulder)"
            )


def memory_estimate(world: GridWorld, params: LearningParams, segments: int, figures: int) -> tuple[int, int]:
    """What a direct run may visit, at most min(grid, the transitions of every segment, backtracks
    included) states, and about how many bytes that would hold."""
    transitions = (segments + params.backtracks * figures) * params.budget_transitions()
    visited = min(world.state_count, transitions + segments + 1)
    need = visited * BYTES_PER_VISITED_STATE
    if world.tile_steps < EAGER_TILE_STEPS:
        need += min(visited * BLOCK_BYTES_PER_VISITED_STATE, world.state_count * BYTES_PER_BLOCK_STATE)
    return visited, need


def size_text(count: float) -> str:
    """Bytes as MiB, or GiB from 1 GiB on."""
    return f"{count / 2**30:.1f} GiB" if count >= 2**30 else f"{count / 2**20:.0f} MiB"


def check_budget(world: GridWorld, params: LearningParams, segments: int, figures: int) -> None:
    """Refuse, before any work, a direct run whose visited states could exceed the memory budget
    (`memory_estimate`)."""
    visited, need = memory_estimate(world, params, segments, figures)
    if need > MEMORY_BUDGET_BYTES:
        raise ArmatureRLError(
            f"this run may visit up to {visited:,} of the {world.state_count:,} grid states "
            f"({segments} segments of up to {params.budget_transitions():,} transitions); that would need about "
            f"{need / 2**30:.1f} GiB, over the budget of {MEMORY_BUDGET_BYTES / 2**30:.0f} GiB: use fewer "
            f"episodes, a coarser step or the corridor method"
        )
