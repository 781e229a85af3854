import math

import numpy as np
import pytest

from armature_rl.errors import ArmatureRLError
from armature_rl.learning import (LearningParams, attempt_rng, learn_segment, q_learning_episodes,
                                  shortest_path)
from armature_rl.rig import rig_from_dict
from armature_rl.world import GridWorld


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
    goal = world.hands[1]
    d0 = 20 * math.sin(math.radians(5))  # chord from 0 to 10 degrees
    distance = world.distances(goal).tolist()
    assert distance[0] == pytest.approx(d0) and distance[1] == pytest.approx(0, abs=1e-12)
    params = LearningParams(alpha=0.5, gamma=0.5, episodes=1, tolerance=1.0, step_cap=50, goal_reward=10.0)
    rng = np.random.default_rng(7)
    draws = np.random.default_rng(7).random(100)  # 2 x step_cap
    # epsilon is 1 in the only episode, so every action is the random one.
    actions = [int(u * 2) for u in draws[50:]]  # per episode: 50 explore draws, then 50 picks
    k = actions.index(0)  # the number of moves into the wall before the goal
    table = None
    generator = q_learning_episodes(world, 0, distance, params, rng, returns := [], steps := [])
    try:
        while True:
            next(generator)
    except StopIteration as stop:
        table = stop.value
    # Each wall move: Q1 <- Q1 + 0.5 * (-d0 + 0.5 * max(Q0, Q1) - Q1) with Q0 = 0,
    # so Q1 = -d0 * (1 - 0.5 ** k).  The goal move is terminal (no bootstrap):
    # Q0 = 0.5 * (10 - 0).
    assert table[0][1] == pytest.approx(-d0 * (1 - 0.5 ** k))
    assert table[0][0] == pytest.approx(5.0)
    assert steps == [k + 1]
    assert returns[0] == pytest.approx(-k * d0 + 10.0)


def test_two_steps_converge_to_the_bellman_fixed_point():
    world = one_joint_world(3)
    goal = world.hands[2]
    distance = world.distances(goal).tolist()
    params = LearningParams(alpha=0.5, gamma=0.5, episodes=400, tolerance=1.0, step_cap=20, goal_reward=0.0)
    generator = q_learning_episodes(world, 0, distance, params, np.random.default_rng(1), [], [])
    try:
        while True:
            next(generator)
    except StopIteration as stop:
        table = stop.value
    # Q(10, +) = -d(20) = 0 (terminal); Q(0, +) = -d(10) + gamma * Q(10, +).
    assert table[1][0] == pytest.approx(-distance[2], abs=1e-6)
    assert table[0][0] == pytest.approx(-distance[1] + 0.5 * table[1][0], abs=1e-6)


def test_same_seed_same_string_other_seed_other_draws(world4, arm4):
    start = arm4.state_of_pose([0, 90, 10, 100])
    goal = world4.hands[arm4.state_of_pose([0, 110, 30, 80])]
    params = LearningParams(episodes=60)
    first = learn_segment(world4, start, goal, params, seed=3)
    again = learn_segment(world4, start, goal, params, seed=3)
    assert first.actions == again.actions and first.episode_steps == again.episode_steps
    other = learn_segment(world4, start, goal, params, seed=4)
    assert other.episode_steps != first.episode_steps
    assert attempt_rng(3, start, goal, 0).random() != attempt_rng(3, start, goal, 1).random()


def test_learned_path_reaches_and_is_no_shorter_than_the_optimum(world4, arm4):
    start = arm4.state_of_pose([0, 90, 10, 100])
    goal = world4.hands[arm4.state_of_pose([0, 110, 30, 80])] + [1.0, 0.0, 0.0]
    result = learn_segment(world4, start, goal, LearningParams(gamma=0.9, goal_reward=100, episodes=200), 0)
    assert result.reached and result.error <= 5.0
    assert len(result.actions) >= result.optimal_steps
    actions, path = shortest_path(world4, start, world4.distances(goal), 5.0)
    assert len(actions) == result.optimal_steps and path[0] == start
    assert world4.distances(goal)[path[-1]] <= 5.0


def test_breadth_first_search_is_exact_on_a_small_grid(arm2):
    world = GridWorld(arm2)
    start = arm2.state_of_pose([0, 0])
    goal_state = arm2.state_of_pose([50, 30])
    actions, path = shortest_path(world, start, world.distances(world.hands[goal_state]), 1e-6)
    # Only the goal pose is within 1e-6, and the grid is a lattice: 5 + 3 moves.
    assert len(actions) == 8 and path[-1] == goal_state
    assert sorted(actions) == sorted("00000" + "222")


def test_planner_solver_is_labelled(world4, arm4):
    start = arm4.state_of_pose([0, 90, 10, 100])
    goal = world4.hands[arm4.state_of_pose([0, 110, 30, 80])]
    result = learn_segment(world4, start, goal, LearningParams(solver="planner"))
    assert result.solver == "planner" and result.train_steps == 0
    # The goal pose itself is 6 moves away; the 5-unit tolerance may allow fewer.
    assert result.reached and len(result.actions) == result.optimal_steps <= 6


@pytest.mark.parametrize("change,allowed", [
    ({"alpha": 0}, r"\(0, 1\]"), ({"alpha": 1.5}, r"\(0, 1\]"), ({"gamma": -0.1}, r"\[0, 1\]"),
    ({"gamma": 1.1}, r"\[0, 1\]"), ({"episodes": 0}, ">= 1"), ({"episodes": -3}, ">= 1"),
    ({"tolerance": -1}, ">= 0"), ({"step_cap": 0}, ">= 1"), ({"alpha": float("nan")}, "number"),
])
def test_hyperparameters_out_of_range_name_the_range(change, allowed):
    with pytest.raises(ArmatureRLError, match=allowed):
        LearningParams(**change).validate()
