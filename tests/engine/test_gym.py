"""The Gymnasium environments (armature_rl/gym.py): the engine's MDP through the env API."""

import gc
import subprocess
import sys
import weakref
from pathlib import Path

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from armature_rl.research import gym as armgym
from armature_rl.core.actions import replay
from armature_rl.common.errors import ArmatureRLError
from armature_rl.drawing.figures import load_figure
from armature_rl.research.gym_render import ARM, GOAL
from armature_rl.drawing.job import learn_figure
from armature_rl.core.params import load_params
from armature_rl.files.report import THESIS_STRINGS
from armature_rl.core.rig_file import load_rig
from armature_rl.core.segments import attempt_rng
from armature_rl.core.world import GridWorld, Goal

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("env_id,kwargs", [
    (armgym.REACH_ID, {}),
    (armgym.REACH_ID, {"rig": "arm2", "goal_in_obs": True}),
    (armgym.REACH_ID, {"goal": (35.0, -60.0, 50.0), "preset": "tuned"}),
    (armgym.FIGURE_ID, {}),
    (armgym.FIGURE_ID, {"figure": "hline", "preset": "tuned", "goal_in_obs": True, "grid_step": 15.0}),
    (armgym.FIGURE_ID, {"rig": str(ROOT / "bench" / "rigs" / "arm7.json"), "figure": "vline"}),
])
def test_check_env_passes(env_id, kwargs):
    env = gymnasium.make(env_id, render_mode="rgb_array", **kwargs)
    check_env(env.unwrapped)
    assert env.unwrapped.action_space.n == 2 * len(env.unwrapped.rig.joints)


def test_the_ids_load_by_module_path_too():
    env = gymnasium.make("armature_rl.gym:" + armgym.FIGURE_ID, figure="vline")
    observation, info = env.reset(seed=0)
    assert info["segments"] == len(load_figure("vline").points) - 1
    assert env.observation_space.contains(observation)


def engine_chain(world, vertices, states, params):
    """What the engine's goals give for a walk through ``states``: per step the reward of the goal
    then current and whether it was reached, the goal moving on at each vertex reached (sec. 6.2)."""
    goals = [Goal(world, v, params) for v in vertices[1:]]
    segment, rewards, reached = 0, [], []
    for state in states[1:]:
        goal = goals[segment]
        goal.distance[state]
        rewards.append(goal.rewards[state])
        reached.append(state in goal.terminal)
        if reached[-1] and segment < len(goals) - 1:
            segment += 1
    return rewards, reached


@pytest.mark.parametrize("preset", ["thesis", "tuned"])
def test_the_thesis_circle_string_gives_the_engine_poses_and_rewards(preset):
    env = armgym.figure_env("circle", preset=preset)
    observation, info = env.reset(seed=0)
    string = THESIS_STRINGS["circle"]
    poses, rewards, flags = [info["pose"]], [], []
    for digit in string:
        observation, reward, terminated, truncated, info = env.step(int(digit))
        assert not terminated and not truncated
        poses.append(info["pose"])
        rewards.append(reward)
        flags.append(info["reached"])
        assert np.array_equal(observation, env.world.coordinates(info["state"]))
    params = load_params(preset)
    world = GridWorld(load_rig("arm4", step=params.grid_step))
    vertices = load_figure("circle").vertices(world.rig.board_z)
    start = world.nearest_state(vertices[0])[0]
    expected_poses, _hands = replay(world.rig, world.pose(start), string)
    assert np.array_equal(np.array(poses), expected_poses)
    states = [world.rig.state_of_pose(p) for p in expected_poses]
    expected_rewards, expected_reached = engine_chain(world, vertices, states, params)
    assert rewards == expected_rewards  # bit for bit: the same tables
    assert flags == expected_reached
    assert rewards[0] == pytest.approx(-np.linalg.norm(world.hand(states[1]) - vertices[1]), abs=1e-9)


def env_q_learning(env, params, seed):
    """Fig. 3.2 and the greedy walk written against the env API alone (a researcher's tabular agent,
    Q keyed by the observation), drawing from the engine's per-segment generator: the figure's
    action string."""
    actions_taken, start = [], None
    count = env.action_space.n
    horizon = 1.0 / (1.0 - params.gamma) if params.q_init == "distance" else 0.0
    _, info = env.reset(seed=seed)
    for segment in range(info["segments"]):
        options = {"segment": segment} | ({} if start is None else {"start_state": start})
        _, info = env.reset(options=options)
        start = info["state"]
        rng = attempt_rng(seed, start, info["goal"], 0)
        table = {}
        for episode in range(params.episodes):
            draws = rng.random(2 * params.step_cap)
            epsilon = 1.0 - episode / params.episodes
            observation, info = env.reset(options=options | {"start_state": start})
            here = tuple(observation)
            table.setdefault(here, [-info["distance"] * horizon] * count)
            for t in range(params.step_cap):
                row = table[here]
                best = max(row)
                ties = [a for a in range(count) if row[a] == best]
                if draws[t] < epsilon:
                    action = int(draws[params.step_cap + t] * count)
                else:
                    action = ties[0] if len(ties) == 1 else ties[int(draws[params.step_cap + t] * len(ties))]
                observation, reward, terminated, truncated, info = env.step(action)
                there = tuple(observation)
                old = row[action]
                if terminated:
                    row[action] = old + params.alpha * (reward - old)
                    break
                if there not in table:
                    table[there] = [reward * horizon] * count
                row[action] = old + params.alpha * (params.gamma * max(table[there]) + reward - old)
                here = there
                if truncated:
                    break
        observation, info = env.reset(options=options | {"start_state": start})
        walk, states, distances = [], [info["state"]], [info["distance"]]
        reached = info["reached"]
        while not reached and len(walk) < params.step_cap:
            row = table.get(tuple(observation)) or [0.0] * count
            ties = [a for a in range(count) if row[a] == max(row)]
            action = ties[int(rng.random() * len(ties))] if len(ties) > 1 else ties[0]
            observation, _, reached, _, info = env.step(action)
            walk.append(action)
            states.append(info["state"])
            distances.append(info["distance"])
        if not reached:  # cut at the closest approach, as the engine's greedy walk is
            closest = min(range(len(states)), key=lambda i: (distances[i], i))
            walk, states = walk[:closest], states[:closest + 1]
        actions_taken += walk
        start = states[-1]
    return "".join(str(a) for a in actions_taken)


@pytest.mark.parametrize("figure,seed", [("semicircle", 0), ("quartercircle", 3)])
def test_tabular_q_learning_through_the_env_learns_the_engines_string(figure, seed):
    params = load_params("thesis")
    env = armgym.figure_env(figure, preset="thesis", chain=False)
    ours = env_q_learning(env, params, seed)
    engine = learn_figure(GridWorld(load_rig("arm4")), load_figure(figure), params, seed)
    assert ours == engine.actions
    assert len(ours) > 0


def test_transitions_equal_grid_worlds_on_ten_thousand_random_steps_of_arm4():
    params = load_params("tuned")
    # Long episodes: each new goal's grid limit is a search of the whole grid (the env's goal radius,
    # min(tolerance, grid limit + slack), is taken as it is, so this world does not search again).
    env = armgym.reach_env(rig="arm4", preset="tuned", step_cap=400)
    world = GridWorld(load_rig("arm4"))
    rng = np.random.default_rng(5)
    _, info = env.reset(seed=11)
    goal, state = Goal(world, info["goal"], params, radius=info["goal_radius"]), info["state"]
    start = state  # every episode starts here: every joint at its minimum
    coordinates = world.coordinates(state)
    terminals = truncations = resets = 0
    for _ in range(10_000):
        action = int(rng.integers(8))
        observation, reward, terminated, truncated, info = env.step(action)
        state = world.step(state, coordinates, action)
        assert info["state"] == state and list(observation) == coordinates
        assert np.array_equal(info["pose"], world.pose(state))
        goal.distance[state]
        assert reward == goal.rewards[state]
        assert terminated == (state in goal.terminal)
        terminals += terminated
        truncations += truncated
        if terminated or truncated:
            resets += 1
            # Every other episode toward a goal a few steps away, so the region is entered now and then.
            options = {}
            if resets % 2:
                near = start
                for _ in range(2):
                    near = world.neighbours(near)[int(rng.integers(8))]
                options = {"goal": world.hand(near)}
            _, info = env.reset(options=options)
            goal, state = Goal(world, info["goal"], params, radius=info["goal_radius"]), info["state"]
            coordinates = world.coordinates(state)
    assert terminals > 5 and truncations > 5


def test_reset_with_a_seed_is_reproducible():
    runs = []
    for _ in range(2):
        env = armgym.reach_env(preset="thesis")
        observation, info = env.reset(seed=42)
        rewards = [env.step(a)[1] for a in (0, 2, 4, 6, 7, 5)]
        runs.append((info["goal"], tuple(observation), rewards))
    assert runs[0] == runs[1]
    other = armgym.reach_env(preset="thesis").reset(seed=43)[1]["goal"]
    assert other != runs[0][0]


def test_the_frame_draws_the_arm_and_the_goal():
    env = armgym.figure_env("circle", render_mode="rgb_array")
    env.reset(seed=0)
    first = env.render()
    assert first.shape == (armgym.RENDER_SIZE, 2 * armgym.RENDER_SIZE, 3) and first.dtype == np.uint8
    for colour in (ARM, GOAL):
        assert (first == colour).all(axis=2).any()
    for action in (4, 4, 4, 6, 6):
        env.step(action)
    assert not np.array_equal(first, env.render())
    assert armgym.figure_env("circle").render() is None  # no render_mode: no frame


def test_mistakes_are_told():
    with pytest.raises(ArmatureRLError, match="no board"):
        armgym.figure_env("circle", rig="arm2")
    env = armgym.figure_env("vline")
    env.reset(seed=0)
    with pytest.raises(ArmatureRLError, match="not one of 0..7"):
        env.step(8)
    with pytest.raises(ArmatureRLError, match="segment 99"):
        env.reset(options={"segment": 99})
    with pytest.raises(ArmatureRLError, match="goal is for"):
        env.reset(options={"goal": (0, 0, 0)})
    with pytest.raises(ArmatureRLError, match="three finite numbers"):
        armgym.reach_env(goal=(1, 2))
    with pytest.raises(ArmatureRLError, match="not on the grid"):
        armgym.reach_env(start_pose=(5, 0, 0, 0))


def test_without_gymnasium_the_message_says_how_to_get_it_and_nothing_else_imports_it():
    code = ("import sys; sys.modules['gymnasium'] = None\n"
            "import armature_rl, armature_rl.cli, armature_rl.drawing.job, armature_rl.research.sweep\n"
            "assert 'ray' not in sys.modules\n"
            "try:\n    import armature_rl.gym\nexcept ImportError as error:\n    print(error)\n")
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert "pip install gymnasium" in done.stdout and "Traceback" not in done.stderr


def test_random_goals_keep_a_bounded_number_of_goal_tables():
    """A goal per episode: the env keeps the tables of the `KEPT_GOALS` goals used last, so its memory
    stops growing (counted in goals alive, each holding its tables; it kept every one)."""
    env = armgym.reach_env(rig="arm4", preset="thesis", step_cap=5)
    made = []
    env.reset(seed=1)
    for episode in range(3 * armgym.KEPT_GOALS):
        made.append(weakref.ref(env._goal()))
        for action in (0, 2, 4, 6, 1):
            env.step(action)
        env.reset()
    gc.collect()
    alive = sum(ref() is not None for ref in made)
    assert len(set(ref() for ref in made[-10:])) == 10  # distinct random goals, the newest kept
    assert alive <= armgym.KEPT_GOALS < len(made)
    # A dropped goal asked for again is made again with the same numbers.
    point = tuple(env.world.hand(123))
    first = env.goal_of(point)
    numbers = (first.distance[123], first.rewards[123])
    for k in range(armgym.KEPT_GOALS + 1):
        env.goal_of(env.world.hand(200 + k))
    again = env.goal_of(point)
    assert again is not first and (again.distance[123], again.rewards[123]) == numbers
    # A figure keeps every vertex's goal however many there are.
    figure = armgym.figure_env("circle")
    assert figure.kept_goals >= len(figure.vertices)


def test_an_unreachable_goal_is_refused_as_the_reach_command_refuses_it(capsys):
    from armature_rl.cli import main

    assert main(["reach", "--rig", "arm2", "--goal", "60,40,0", "--preset", "thesis"]) != 0
    said = capsys.readouterr().err.strip().split(": ", 1)[1]
    assert "out of reach" in said
    with pytest.raises(ArmatureRLError) as refused:
        armgym.reach_env(rig="arm2", goal=(60, 40, 0))
    assert str(refused.value) == said
    env = armgym.reach_env(rig="arm2")
    env.reset(seed=0)
    with pytest.raises(ArmatureRLError, match="out of reach"):
        env.reset(options={"goal": (60, 40, 0)})
    reachable = tuple(env.world.hand(7))
    assert env.reset(options={"goal": reachable})[1]["goal"] == reachable


def test_a_chains_frame_draws_each_bone_not_a_line_from_shoulder_to_hand():
    from armature_rl.core.rig_file import rig_from_dict
    from armature_rl.research.gym_render import _pixels

    from .oracles import bone_frames
    from .test_chain import HAND_BUILT

    rig = rig_from_dict(HAND_BUILT)
    env = armgym.reach_env(rig=rig, render_mode="rgb_array")
    pose = (30.0, 30.0, -30.0, 90.0, 30.0)
    env.reset(seed=0, options={"start_pose": pose})
    frames = bone_frames(rig.chain, np.array([pose]))[0]
    truth = np.vstack([frames[:, :3, 3], (frames[-1] @ np.append(HAND_BUILT["end_effector"]["point"], 1.0))[:3]])
    np.testing.assert_allclose(env.joint_points(), truth, atol=1e-9)
    image = env.render()[:, :armgym.RENDER_SIZE]  # the board view
    shoulder, elbow, hand = _pixels(truth[[0, 1, 3]], (0, 1), armgym.RENDER_SIZE, 2.2 * rig.reach, (0.0, 0.0))
    line = hand - shoulder
    off = abs(line[0] * (elbow - shoulder)[1] - line[1] * (elbow - shoulder)[0]) / np.linalg.norm(line)
    assert off > 3  # the elbow is well off the shoulder-to-hand line, and drawn
    column, row = np.rint(elbow).astype(int)
    assert (image[row - 1:row + 2, column - 1:column + 2] == ARM).all(axis=2).any()


def test_a_random_goal_is_its_own_grid_poses_hand_at_no_search():
    """A drawn goal is a grid pose's hand: its grid limit is 0, not a search's estimate (arm7's IK
    estimate gave 0.1 to 0.54, widening the tuned goal region to 2.5, at 0.4 s a goal)."""
    params = load_params("tuned")
    env = armgym.reach_env(rig=str(ROOT / "bench" / "rigs" / "arm7.json"), preset="tuned")
    for seed in range(3):
        _, info = env.reset(seed=seed)
        goal = env._goal()
        assert goal.grid_limit == 0.0 and info["goal_radius"] == params.slack
        state = env.world.grid_limits([info["goal"]])[0][0]
        assert env.world.hand(state) == info["goal"]
