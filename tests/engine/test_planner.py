"""A* against breadth-first search on the same graphs (BFS is this test's reference only)."""

from collections import deque

import numpy as np
import pytest

from armature_rl.drawing.figures import THESIS_FIGURES, load_figure
from armature_rl.core.params import LearningParams, load_params
from armature_rl.core.planner import shortest_path
from armature_rl.core.segments import learn_segment
from armature_rl.core.world import GridWorld, Goal


def breadth_first_steps(world: GridWorld, start: int, goal: Goal) -> int | None:
    depth, queue = {start: 0}, deque([start])
    while queue:
        state = queue.popleft()
        if goal.distance[state] <= goal.radius:
            return depth[state]
        for nxt in world.neighbours(state):
            if nxt not in depth:
                depth[nxt] = depth[state] + 1
                queue.append(nxt)
    return None


def test_a_star_is_exact_on_a_small_grid(arm2):
    world = GridWorld(arm2)
    start = arm2.state_of_pose([0, 0])
    goal_state = arm2.state_of_pose([50, 30])
    goal = Goal(world, world.hand(goal_state), LearningParams(tolerance=1e-6))
    found = shortest_path(world, start, goal)
    # Only the goal pose is within 1e-6, and the grid is a lattice: 5 + 3 moves.
    assert found.steps == 8 and found.states[0] == start and found.states[-1] == goal_state
    assert sorted(found.actions) == sorted("00000" + "222") and found.reason is None


def test_a_star_equals_breadth_first_search_on_every_thesis_segment(arm4, world4):
    params = load_params("tuned")
    compared = 0
    for name in THESIS_FIGURES:
        vertices = load_figure(name).vertices(arm4.board_z)
        states = world4.grid_limits(vertices)[0]
        for start, point in zip(states[:-1], vertices[1:]):
            goal = Goal(world4, point, params)
            found = shortest_path(world4, start, goal)
            assert found.steps == breadth_first_steps(world4, start, goal), (name, start)
            assert len(found.states) == found.steps + 1 and goal.distance[found.states[-1]] <= goal.radius
            compared += 1
    assert compared == 37


def test_the_length_alone_on_a_small_whole_grid_is_a_stars_by_breadth_first_arrays(arm2, arm4):
    """`length_only` on a whole grid whose hands are kept (`planner._grid_length`): the length A* finds,
    a start in the region 0, an unreachable point unreachable; with walls it is A* itself."""
    params = load_params("tuned")
    world, fresh = GridWorld(arm4), GridWorld(arm4)
    rng = np.random.default_rng(3)
    for start, end in rng.integers(0, arm4.state_count, size=(12, 2)).tolist():
        goal = Goal(world, world.hand(end), params)
        alone = shortest_path(world, start, goal, length_only=True)
        assert alone.actions is None and alone.reason is None
        assert alone.steps == shortest_path(fresh, start, Goal(fresh, fresh.hand(end), params)).steps, (start, end)
    here = shortest_path(world, 5, Goal(world, world.hand(5), params), length_only=True)
    assert here.steps == 0
    small = GridWorld(arm2)
    far = shortest_path(small, 0, Goal(small, (500.0, 0.0, 0.0), LearningParams(tolerance=1.0)), length_only=True)
    assert far.steps is None and far.reason == "unreachable"
    walled = world.restricted([7, 8], world.hands_of([7, 8]))
    assert shortest_path(walled, 7, Goal(walled, walled.hand(8), LearningParams(tolerance=0.0)),
                         length_only=True).steps == (0 if walled.hand(7) == walled.hand(8) else 1)


def test_no_path_when_no_grid_pose_is_in_the_region_and_a_budget_says_so(arm2, world4, arm4):
    world = GridWorld(arm2)
    far = shortest_path(world, 0, Goal(world, (500.0, 0.0, 0.0), LearningParams(tolerance=1.0)))
    assert far.actions is None and far.reason == "unreachable"
    here = shortest_path(world, 7, Goal(world, world.hand(7), LearningParams(tolerance=0.0)))
    assert (here.actions, here.states) == ("", [7])
    start = arm4.state_of_pose([0, 90, 10, 100])
    point = np.array(world4.hand(arm4.state_of_pose([90, 10, 200, 0])))
    short = shortest_path(world4, start, Goal(world4, point, LearningParams(tolerance=1.0)), budget=10)
    assert short.steps is None and short.reason == "budget" and short.expanded == 10


def test_learned_path_reaches_and_is_no_shorter_than_the_optimum(world4, arm4):
    start = arm4.state_of_pose([0, 90, 10, 100])
    point = np.array(world4.hand(arm4.state_of_pose([0, 110, 30, 80]))) + [1.0, 0.0, 0.0]
    params = LearningParams(gamma=0.9, goal_reward=100, episodes=200)
    result = learn_segment(world4, start, point, params, 0)
    assert result.reached and result.error <= 5.0
    assert len(result.actions) >= result.optimal_steps
    assert shortest_path(world4, start, Goal(world4, point, params)).steps == result.optimal_steps


def test_a_corridor_of_narrow_blocks_is_searched_on_its_move_table_as_on_its_neighbours():
    """On a corridor of a seven-joint arm (narrow blocks) A* reads its moves from the corridor's table
    (`GridWorld.corridor_moves`); the same searches through `GridWorld.neighbours` (the corridor's
    arrays set aside) give the same actions, states and expansions, and both agree with BFS."""
    from pathlib import Path

    from armature_rl.core.corridor import box_states, filled
    from armature_rl.core.rig_file import load_rig

    rig = load_rig(str(Path(__file__).resolve().parents[2] / "bench" / "rigs" / "arm7.json"))
    world = GridWorld(rig)
    assert not world.index.wide
    ends = np.array([[20.0, -30.0, 10.0, 20.0, 40.0, 60.0, 0.0], [40.0, -10.0, 30.0, 60.0, 30.0, 50.0, 10.0]])
    states = box_states(world, filled(ends, rig.steps), 1)
    corridor = world.restricted(states, world.hands_of(states))
    start = rig.state_of_pose(ends[0])
    params = LearningParams(tolerance=3.0)
    for pose in ([30.0, -20.0, 20.0, 40.0, 40.0, 60.0, 0.0], [40.0, -10.0, 30.0, 60.0, 30.0, 50.0, 10.0]):
        goal = Goal(corridor, corridor.hand(rig.state_of_pose(pose)), params, radius=3.0)
        tabled = shortest_path(corridor, start, goal)
        corridor.corridor, corridor.optima = None, {}  # the narrow search, through `neighbours`
        listed = shortest_path(corridor, start, goal)
        corridor.corridor, corridor.optima = (np.sort(states), world.hands_of(np.sort(states))), {}
        assert tabled.actions is not None and tabled.steps >= 1
        assert (tabled.actions, tabled.states, tabled.expanded) == (listed.actions, listed.states, listed.expanded)
        assert tabled.steps == breadth_first_steps(corridor, start, goal)


ARM7_CORRIDOR = [[20.0, -30.0, 10.0, 20.0, 40.0, 60.0, 0.0], [30.0, -20.0, 20.0, 40.0, 40.0, 60.0, 0.0],
                 [40.0, -10.0, 30.0, 60.0, 30.0, 50.0, 10.0], [50.0, 0.0, 40.0, 70.0, 20.0, 40.0, 20.0]]
ARM4_CORRIDOR = np.round(np.linspace([10.0, 20.0, 30.0, 40.0], [22.0, 31.0, 41.0, 60.0], 4)).tolist()


@pytest.mark.parametrize("rig_name", ["arm7", "arm4 at 1 degree"])
def test_the_length_alone_on_a_corridor_is_a_stars_by_breadth_first_arrays(rig_name):
    """Where only the number of actions is wanted (a learned segment's optimum), a corridor is
    searched breadth first over its move table in arrays, of narrow blocks (arm7) and of wide ones
    (arm4's `fine` corridors, where A* in Python was a tenth of HELLO WORLD): the same length as A*,
    with no path, and "unreachable" where no corridor state is in the region."""
    from pathlib import Path

    from armature_rl.core.corridor import box_states, filled
    from armature_rl.core.rig_file import load_rig

    rig = (load_rig(str(Path(__file__).resolve().parents[2] / "bench" / "rigs" / "arm7.json")) if rig_name == "arm7"
           else load_rig("arm4", step=1.0))
    poses = ARM7_CORRIDOR if rig_name == "arm7" else ARM4_CORRIDOR
    world = GridWorld(rig)
    assert world.index.wide == (rig_name != "arm7")
    ends = np.array([poses[0], poses[-1]])
    states = box_states(world, filled(ends, rig.steps), 1)
    corridor = world.restricted(states, world.hands_of(states))
    start = rig.state_of_pose(ends[0])
    params = LearningParams(tolerance=3.0)
    lengths = []
    for pose in poses:
        for radius in (0.5, 3.0):
            goal = Goal(corridor, corridor.hand(rig.state_of_pose(pose)), params, radius=radius)
            counted = shortest_path(corridor, start, goal, length_only=True)
            searched = shortest_path(corridor, start, goal)
            assert counted.actions is None and counted.reason is None
            assert counted.steps == searched.steps == breadth_first_steps(corridor, start, goal)
            lengths.append(counted.steps)
    assert lengths[0] == 0 and max(lengths) >= 5  # the start's own region, and a walk of several moves
    far = Goal(corridor, (500.0, 500.0, 500.0), params, radius=1.0)
    assert shortest_path(corridor, start, far, length_only=True).reason == "unreachable"
    if corridor.index.wide:  # past the budget a wide corridor keeps A*, which says so: its answer stays
        size = len(corridor.corridor[0])
        corridor.optima = {}
        assert shortest_path(corridor, start, far, budget=size - 1, length_only=True).reason == "budget"
        assert shortest_path(corridor, start, far, budget=size, length_only=True).reason == "unreachable"
