"""Search link lengths a1, a2 and the board distance c for the 4-DOF arm.

The thesis gives none of the three.  A geometry is acceptable when every
vertex of the seven figures lies within 5 units of some grid pose's hand
(found exhaustively: the "grid limit"); among those, prefer the one whose
chained breadth-first optimum (each segment from where the previous ended)
needs the shortest longest segment, then the fewest steps, since a long
detour is where the learner fails.  Defaults search around the shipped
choice; widen the ranges to repeat the full search (slow: hours).

    python bench/geometry_search.py [--a1 80:90] [--a2 50:60] [--c 58:68]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout, not installed

from armature_rl.drawing.figures import THESIS_FIGURES, load_figure  # noqa: E402
from armature_rl.core.params import LearningParams  # noqa: E402
from armature_rl.core.segments import learn_segment  # noqa: E402
from armature_rl.core.rig_file import load_rig  # noqa: E402
from armature_rl.core.world import GridWorld  # noqa: E402


def span(text: str) -> range:
    low, high = (int(v) for v in text.split(":"))
    return range(low, high + 1)


def grid_limits(hands: np.ndarray, points: np.ndarray) -> np.ndarray:
    return np.array([np.sqrt(((hands - p) ** 2).sum(axis=1)).min() for p in points])


def chained_optimum(world: GridWorld, figures, board_z: float) -> list[int]:
    planner = LearningParams(solver="planner", tolerance=5.0)
    lengths = []
    for figure in figures:
        vertices = figure.vertices(board_z)
        state = world.nearest_state(vertices[0])[0]
        for goal in vertices[1:]:
            result = learn_segment(world, state, goal, planner)
            lengths.append(len(result.actions) if result.reached else 999)
            state = result.end_state
    return lengths


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--a1", type=span, default=span("80:90"))
    parser.add_argument("--a2", type=span, default=span("50:60"))
    parser.add_argument("--c", type=span, default=span("58:68"))
    parser.add_argument("--limit", type=float, default=5.0, help="largest acceptable grid limit")
    args = parser.parse_args()
    base = load_rig("arm4")
    figures = [load_figure(name) for name in THESIS_FIGURES]
    rows = []
    for a1 in args.a1:
        for a2 in args.a2:
            if a2 >= a1:
                continue
            rig = base.with_links([a1, a2])
            hands = rig.hand_positions()
            for c in args.c:
                points = np.concatenate([f.vertices(c) for f in figures])
                worst = grid_limits(hands, points).max()
                if worst <= args.limit:
                    rows.append((a1, a2, c, worst))
    print(f"{len(rows)} geometries with every vertex within {args.limit} of the grid", flush=True)
    scored = []
    for a1, a2, c, worst in rows:
        world = GridWorld(base.with_links([a1, a2]))
        lengths = chained_optimum(world, figures, c)
        scored.append((max(lengths), sum(lengths), worst, a1, a2, c))
    scored.sort()
    print("longest segment, total steps, worst grid limit, a1, a2, c")
    for row in scored[:15]:
        print(f"{row[0]:3d} {row[1]:4d} {row[2]:6.2f} {row[3]:4d} {row[4]:4d} {row[5]:4d}")


if __name__ == "__main__":
    main()
