import numpy as np
from armature_rl.params import LearningParams, load_params
from armature_rl.segments import attempt_rng, drain, learn_segment, learn_segment_steps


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
