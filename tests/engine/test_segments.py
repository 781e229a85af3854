import numpy as np
from armature_rl.core.params import LearningParams, load_params
from armature_rl.core.segments import attempt_rng, drain, learn_segment, learn_segment_steps


def test_same_seed_same_string_other_seed_other_draws(world4, arm4):
    start = arm4.state_of_pose([0, 90, 10, 100])
    goal = np.array(world4.hand(arm4.state_of_pose([0, 110, 30, 80])))
    params = LearningParams(episodes=60)
    first = learn_segment(world4, start, goal, params, seed=3)
    again = learn_segment(world4, start, goal, params, seed=3)
    assert first.actions == again.actions and first.episode_steps == again.episode_steps
    other = learn_segment(world4, start, goal, params, seed=4)
    assert other.episode_steps != first.episode_steps
    assert attempt_rng(3, start, goal, 0).random() != attempt_rng(3, start, goal, 1).random()


def test_planner_solver_is_labelled(world4, arm4):
    start = arm4.state_of_pose([0, 90, 10, 100])
    goal = np.array(world4.hand(arm4.state_of_pose([0, 110, 30, 80])))
    result = learn_segment(world4, start, goal, LearningParams(solver="planner"))
    assert result.solver == "planner" and result.train_steps == 0 and result.episode_returns == []
    # The goal pose itself is 6 moves away; the 5-unit tolerance may allow fewer.
    assert result.reached and len(result.actions) == result.optimal_steps <= 6


def test_restarts_keep_every_attempts_curves(world4, arm4):
    # Thesis settings with few episodes rarely reach: each attempt adds its episodes.
    start = arm4.state_of_pose([0, 90, 10, 100])
    goal = np.array(world4.hand(arm4.state_of_pose([40, 150, 90, 20])))
    params = LearningParams(episodes=5, step_cap=10, restarts=3).validate()
    steps = learn_segment_steps(world4, start, goal, params, 0)
    yields = 0
    try:
        while True:
            next(steps)
            yields += 1
    except StopIteration as stop:
        result = stop.value
    assert not result.reached and result.attempts == 4
    assert yields == 1 + 4 * 5  # the setup, then one per episode
    assert len(result.episode_returns) == len(result.episode_steps) == 20
    assert result.train_steps == sum(result.episode_steps)


def test_a_variant_learns_afresh_and_reproducibly(world4, arm4):
    start = arm4.state_of_pose([0, 90, 10, 100])
    goal = np.array(world4.hand(arm4.state_of_pose([20, 130, 50, 60])))
    params = load_params("thesis")
    base = drain(learn_segment_steps(world4, start, goal, params, 0, variant=0))
    variant = drain(learn_segment_steps(world4, start, goal, params, 0, variant=1))
    assert variant.episode_steps != base.episode_steps
    assert drain(learn_segment_steps(world4, start, goal, params, 0, variant=1)).actions == variant.actions


def _circle_segment(world4):
    """The thesis circle's fifth segment from where the thesis preset (seed 0) ends the fourth: a
    segment the thesis's learner does not reach (measured)."""
    from armature_rl.drawing.figures import load_figure

    vertices = load_figure("circle").vertices(world4.rig.board_z)
    thesis = load_params("thesis")
    state = world4.nearest_state(vertices[0])[0]
    for vertex in vertices[1:5]:
        state = learn_segment(world4, state, vertex, thesis, 0).end_state
    return state, vertices[5], thesis


def test_second_way_learns_an_unreached_segment_again_in_a_reach_corridor(world4):
    from dataclasses import replace

    state, vertex, thesis = _circle_segment(world4)
    given_up = learn_segment(world4, state, vertex, thesis, 0)
    assert not given_up.reached and given_up.solver == "qlearning"
    again = learn_segment(world4, state, vertex, replace(thesis, second_way="corridor"), 0)
    assert again.reached and again.solver == "qlearning in a reach corridor"
    assert again.error <= again.goal_radius == given_up.goal_radius  # the same goal region
    assert again.optimal_steps == given_up.optimal_steps  # the whole grid's optimum, not the corridor's
    assert again.attempts > given_up.attempts and again.train_steps > given_up.train_steps
    # The string replays on the whole grid (no wall in it) through the learned states.
    from armature_rl.core.actions import replay

    poses, _hands = replay(world4.rig, world4.pose(state), again.actions)
    assert np.array_equal(poses, world4.poses_of(again.states))
