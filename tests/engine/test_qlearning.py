import math

import numpy as np
import pytest

from armature_rl.core.params import LearningParams
from armature_rl.core.qlearning import greedy_path, q_learning_episodes
from armature_rl.core.rig_file import rig_from_dict
from armature_rl.core.segments import drain
from armature_rl.core.world import GridWorld, Goal


def one_joint_world(stops: int) -> GridWorld:
    """A 'finger' of length 10 on a grid of 10 degrees: a tiny MDP to work by hand."""
    return GridWorld(rig_from_dict({
        "id": "finger", "links": {"a": 10.0},
        "joints": [{"name": "j", "min": 0, "max": 10 * (stops - 1), "step": 10}],
        "dh": [{"a": "a"}],
    }))


def test_one_episode_of_fig_3_2_by_hand():
    # Two states, 0 and 10 degrees; the goal is the hand at 10 degrees.
    # Action 0 (+10) reaches it, action 1 (-10) hits the limit and stays.
    world = one_joint_world(2)
    params = LearningParams(alpha=0.5, gamma=0.5, episodes=1, tolerance=1.0, step_cap=50, goal_reward=10.0)
    goal = Goal(world, np.array(world.hand(1)), params)
    d0 = 20 * math.sin(math.radians(5))  # chord from 0 to 10 degrees
    assert goal.distance[0] == pytest.approx(d0) and goal.distance[1] == pytest.approx(0, abs=1e-12)
    draws = np.random.default_rng(7).random(100)  # 2 x step_cap
    # epsilon is 1 in the only episode, so every action is the random one.
    actions = [int(u * 2) for u in draws[50:]]  # per episode: 50 explore draws, then 50 picks
    k = actions.index(0)  # the number of moves into the wall before the goal
    learned = drain(q_learning_episodes(world, 0, goal, params, np.random.default_rng(7)))
    # Each wall move: Q1 <- Q1 + 0.5 * (-d0 + 0.5 * max(Q0, Q1) - Q1) with Q0 = 0,
    # so Q1 = -d0 * (1 - 0.5 ** k).  The goal move is terminal (no bootstrap):
    # Q0 = 0.5 * (10 - 0).
    assert learned.table[0][1] == pytest.approx(-d0 * (1 - 0.5 ** k))
    assert learned.table[0][0] == pytest.approx(5.0)
    assert learned.steps == [k + 1]
    assert learned.returns[0] == pytest.approx(-k * d0 + 10.0)


def test_two_steps_converge_to_the_bellman_fixed_point():
    world = one_joint_world(3)
    params = LearningParams(alpha=0.5, gamma=0.5, episodes=400, tolerance=1.0, step_cap=20, goal_reward=0.0)
    goal = Goal(world, np.array(world.hand(2)), params)
    table = drain(q_learning_episodes(world, 0, goal, params, np.random.default_rng(1))).table
    # Q(10, +) = -d(20) = 0 (terminal); Q(0, +) = -d(10) + gamma * Q(10, +).
    assert table[1][0] == pytest.approx(-goal.distance[2], abs=1e-6)
    assert table[0][0] == pytest.approx(-goal.distance[1] + 0.5 * table[1][0], abs=1e-6)
    # The greedy walk follows it: two moves up, into the goal.
    actions, states, reached = greedy_path(world, 0, table, goal, params, np.random.default_rng(0))
    assert (actions, states, reached) == ("00", [0, 1, 2], True)


def test_distance_initialisation_starts_rows_at_the_return_of_staying_put():
    world = one_joint_world(4)
    params = LearningParams(gamma=0.5, episodes=1, step_cap=1, tolerance=1.0, q_init="distance")
    goal = Goal(world, np.array(world.hand(3)), params)
    table = drain(q_learning_episodes(world, 0, goal, params, np.random.default_rng(3))).table
    visited = [s for s in table if s != 0]
    assert visited
    for state in visited:  # one step: the row entered is untouched
        assert table[state] == [pytest.approx(-goal.distance[state] * 2)] * 2


def test_an_unreached_walk_is_cut_at_its_closest_approach():
    # A goal between the hands at 20 and 30 degrees, nearer 20, with a region
    # holding no grid pose: a policy of always "up" walks past it.
    world = one_joint_world(5)
    params = LearningParams(step_cap=6, tolerance=0.1)
    between = Goal(world, 0.6 * np.array(world.hand(2)) + 0.4 * np.array(world.hand(3)), params)
    assert between.grid_limit > between.radius  # no grid pose in the region
    up = {state: [1.0, 0.0] for state in range(world.state_count)}
    actions, states, reached = greedy_path(world, 0, up, between, params, np.random.default_rng(0))
    assert not reached and actions == "00" and states == [0, 1, 2]


def test_a_walk_into_a_corridor_wall_records_no_action():
    """A greedy move into a wall of a corridor leaves the arm where it is; the string is replayed without
    the walls, so the bump must not be in it (recorded, it moved the arm in the replay, and every pose
    after it: "Horse" once drew its e 2 degrees off)."""
    from armature_rl.core.actions import replay

    world = one_joint_world(5)
    params = LearningParams(step_cap=6, tolerance=0.1)
    goal = Goal(world, np.array(world.hand(0)), params)
    walled = world.restricted([0, 1, 2], world.hands_of([0, 1, 2]))  # 30 and 40 degrees are walls
    # At 20 degrees up (into the wall) and down tie; at 10, down; seed 2 picks up twice first at 20.
    table = {2: [1.0, 1.0], 1: [0.0, 1.0], 0: [0.0, 0.0]}
    actions, states, reached = greedy_path(walled, 2, table, goal, params, np.random.default_rng(2))
    assert reached and states == [2, 1, 0] and actions == "11"
    poses, _ = replay(world.rig, world.pose(2), actions)
    assert world.rig.state_of_pose(poses[-1]) == 0


def test_two_learners_paused_in_turn_on_one_world_learn_what_each_learns_alone(arm4):
    # Each pauses after every episode (a panel's timer slices them so); while one waits the other
    # enters blocks of the world they share, whose moves into the first one's blocks it fills in.
    from armature_rl.core.world import GridWorld as World
    params = LearningParams(episodes=60, step_cap=60, tolerance=4.0, goal_reward=100.0, q_init="distance")
    # From one start toward two goals: each explores blocks around the start the other has not.
    start = arm4.state_of_pose([40, 90, 120, 70])
    starts = [start, start]
    targets = [arm4.state_of_pose([70, 40, 60, 120]), arm4.state_of_pose([10, 150, 200, 30])]

    def run(world, interleaved):
        goals = [Goal(world, np.array(world.hand(t)), params) for t in targets]
        runs = [q_learning_episodes(world, s, g, params, np.random.default_rng(k))
                for k, (s, g) in enumerate(zip(starts, goals))]
        results = [None, None]
        order = [0, 1] * params.episodes if interleaved else [0] * params.episodes + [1] * params.episodes
        for k in order + [0, 1]:
            if results[k] is None:
                try:
                    next(runs[k])
                except StopIteration as stop:
                    results[k] = stop.value
        return [(r.table, r.returns, r.steps) for r in results]

    assert run(World(arm4), True) == run(World(arm4), False)
