"""A 7-DOF human arm (bench/rigs/arm7.json, issue 12): nothing over its 234 million grid states is
made, its blocks are narrow, its goal numbers are the same as per-block ones, and it learns a reach."""

import math
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from armature_rl import job as job_module
from armature_rl import kinematics, planner
from armature_rl.figures import load_figure
from armature_rl.job import LearningJob, Task, reach_task
from armature_rl.params import load_params
from armature_rl.rig import load_rig
from armature_rl.world import GridWorld, Goal, tile_steps

ROOT = Path(__file__).resolve().parents[2]
ARM7 = ROOT / "bench" / "rigs" / "arm7.json"


@pytest.fixture(scope="module")
def arm7():
    return load_rig(str(ARM7))


def test_the_rig_file_is_what_its_script_writes():
    done = subprocess.run([sys.executable, str(ROOT / "bench" / "rigs" / "make_arm7.py"), "--check"],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, "bench/rigs/arm7.json is stale: run bench/rigs/make_arm7.py"


def test_a_human_arm_of_seven_joints(arm7):
    assert [j.name for j in arm7.joints] == ["sh_flex", "sh_abd", "sh_rot", "el_flex", "fa_twist",
                                             "wr_flex", "wr_dev"]
    assert [j.bone for j in arm7.joints] == ["upper_arm"] * 3 + ["forearm"] * 2 + ["hand"] * 2
    assert arm7.shape == (24, 22, 17, 16, 17, 16, 6) and arm7.state_count == 234_381_312
    assert arm7.chain.segments() == pytest.approx([85, 55, 10]) and arm7.board_z == 63.0
    poses = np.zeros((3, 7))
    poses[1, 0] = 90  # shoulder flexion: the arm straight ahead, toward the board
    poses[2, [0, 3]] = 90  # and the elbow bent up
    np.testing.assert_allclose(arm7.forward_kinematics(poses), [[0, -150, 0], [0, 0, 150], [0, 65, 85]],
                               atol=1e-9)


def test_fast_chain_kinematics_are_the_bone_rotations_numbers_bit_for_bit(arm7):
    lo = np.array([j.minimum for j in arm7.joints])
    hi = np.array([j.maximum for j in arm7.joints])
    poses = lo + (hi - lo) * np.random.default_rng(7).random((300, 7))
    chain = arm7.chain
    assert np.array_equal(arm7.forward_kinematics(poses), chain.end_of_rotations(chain.bone_rotations(poses)))


def test_blocks_are_narrow_on_many_joints():
    assert [tile_steps(j) for j in range(1, 11)] == [4, 4, 4, 4, 3, 2, 2, 2, 1, 1]


def test_the_ik_atlas_stays_small_and_still_finds_the_figure(arm7):
    poses, _hands = kinematics.atlas(arm7)
    assert len(poses) <= kinematics.ATLAS_MAX_POSES < 22_215_600  # the 15 degree atlas's size
    assert kinematics.atlas_step(load_rig("arm4", step=1)) == kinematics.ATLAS_STEP
    world = GridWorld(arm7)
    _states, limits = world.grid_limits(load_figure("quartercircle").vertices(arm7.board_z))
    assert world.limits_estimated and max(limits) < 2.0
    assert world.cached_states == 0


def test_goal_numbers_entered_per_state_are_the_block_numbers(arm7):
    world = GridWorld(arm7)
    params = load_params("tuned")
    point = (10.0, -20.0, 63.0)
    goal = Goal(world, point, params, radius=4.0)
    states = np.random.default_rng(1).integers(0, arm7.state_count, 200).tolist()
    hands = world.hands_of(states)
    total = np.square(hands[:, 0] - point[0])
    total += np.square(hands[:, 1] - point[1])
    total += np.square(hands[:, 2] - point[2])
    d = np.sqrt(total)
    assert [goal.distance[s] for s in states] == d.tolist()
    assert [goal.rewards[s] for s in states] == (-d + 100.0 * (d <= 4.0)).tolist()
    assert {s for s in states if s in goal.terminal} == {s for s, k in zip(states, d.tolist()) if k <= 4.0}
    # Only the states asked for are entered; their blocks' numbers are kept as arrays.
    assert len(goal.distance) == len(set(states)) and world.cached_states <= 128 * len(states)


def test_a_reach_is_learned_without_anything_over_the_grid(arm7):
    world = GridWorld(arm7)
    start = [60, -20, 0, 60, 0, 0, 0]
    goal = np.array(world.hand(arm7.state_of_pose([80, -30, 10, 70, 0, 0, 0]))) + [1.0, -0.5, 0.5]
    job = LearningJob(world, [reach_task(world, start, goal)], replace(load_params("tuned"), episodes=30))
    result = job.run()[0]
    assert result.complete and result.segments[0].optimal_steps == 5
    assert world.cached_states < 1_000_000  # blocks around the states visited, not the grid
    # The A* optimum is kept with the world: asked again, it is not searched again.
    again = planner.shortest_path(world, result.start_state, Goal(world, goal, job.params))
    assert again is planner.shortest_path(world, result.start_state, Goal(world, goal, job.params))
    assert again.steps == 5


def test_the_memory_estimate_counts_narrow_blocks_dearer(arm7):
    params = load_params("tuned")
    job = LearningJob(GridWorld(arm7), [Task(load_figure("quartercircle"))], params)
    visited = (3 + 6) * 150_000 + 4
    need = visited * (job_module.BYTES_PER_VISITED_STATE + job_module.BLOCK_BYTES_PER_VISITED_STATE)
    assert job_module.memory_estimate(job.world, params, 3, 1) == (visited, need)
    assert job.memory_note() == (
        f"this run may visit up to {visited:,} of the 234,381,312 grid states (3 segments of up to 150,000 "
        f"transitions, and up to 6 backtracks per figure): up to about {need / 2**30:.1f} GiB")
    # The blocks never hold more than the grid: a run that could visit every state.
    visited, need = job_module.memory_estimate(job.world, replace(params, episodes=100_000), 40, 7)
    assert visited == arm7.state_count
    assert need == arm7.state_count * (job_module.BYTES_PER_VISITED_STATE + job_module.BYTES_PER_BLOCK_STATE)
    assert math.isclose(job_module.memory_estimate(GridWorld(load_rig("arm4")), params, 3, 1)[1],
                        min(76_000, visited) * job_module.BYTES_PER_VISITED_STATE)
