"""A 7-DOF human arm (bench/rigs/arm7.json, issue 12): nothing over its 234 million grid states is
made, its blocks are narrow, its goal numbers are the same as per-block ones, and it learns a reach."""

import math
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from armature_rl.drawing import budget, chaining
from armature_rl.core import kinematics, planner
from armature_rl.drawing.figures import load_figure
from armature_rl.drawing.job import LearningJob, reach_task
from armature_rl.drawing.tasks import Task
from armature_rl.core.params import load_params
from armature_rl.core.rig_file import load_rig
from armature_rl.core.world import GridWorld, Goal, tile_steps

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
    need = visited * (budget.BYTES_PER_VISITED_STATE + budget.BLOCK_BYTES_PER_VISITED_STATE)
    assert budget.memory_estimate(job.world, params, 3, 1) == (visited, need)
    assert job.memory_note() == (
        f"this run may visit up to {visited:,} of the 234,381,312 grid states (3 segments of up to 150,000 "
        f"transitions, and up to 6 backtracks per figure): up to about {need / 2**30:.1f} GiB")
    # The blocks never hold more than the grid: a run that could visit every state.
    visited, need = budget.memory_estimate(job.world, replace(params, episodes=100_000), 40, 7)
    assert visited == arm7.state_count
    assert need == arm7.state_count * (budget.BYTES_PER_VISITED_STATE + budget.BYTES_PER_BLOCK_STATE)
    assert math.isclose(budget.memory_estimate(GridWorld(load_rig("arm4")), params, 3, 1)[1],
                        min(76_000, visited) * budget.BYTES_PER_VISITED_STATE)


def test_tracking_starts_leave_the_configuration_that_cannot_draw_the_backslash_line(arm7):
    # The grid pose nearest bsline's first vertex has the shoulder abducted over the head: IK tracking
    # the line from it ends at the joint limits 59 units from the line's end; the tracking starts can
    # follow it, each with the hand near the first vertex.
    from armature_rl.drawing import reference

    world = GridWorld(arm7)
    figure = load_figure("bsline")
    first = figure.vertices(arm7.board_z)[0]
    nearest = world.nearest_state(first)[0]
    starts = reference.tracking_starts(world, figure, 5.0, arm7.board_z)
    assert starts and nearest not in starts
    assert all(np.linalg.norm(np.array(world.hand(s)) - first) <= 5.0 for s in starts)
    outline = figure.outline()
    points = reference.points_at(outline, np.linspace(0.0, 1.0, 40))
    targets = np.column_stack([points, np.full(len(points), arm7.board_z)])
    excess = reference._tracked_excess(arm7, targets, world.poses_of([nearest, starts[0]]))
    assert excess[0] > 10 * reference.RESEED_EXCESS and excess[1] <= reference.RESEED_EXCESS


def test_a_dead_end_is_where_ik_from_the_start_cannot_reach_the_goal(arm7):
    from armature_rl.core.segments import SegmentResult

    world = GridWorld(arm7)
    stuck = arm7.state_of_pose([-50, -160, 20, 140, 10, -50, -20])  # bsline's 2nd segment's end, tuned, seed 0
    vertices = load_figure("bsline").vertices(arm7.board_z)

    def unreached(goal):
        return SegmentResult(stuck, tuple(goal), "", [stuck], False, 20.0, None, 0, 1, "qlearning", 2.5)

    assert LearningJob._dead_end(world, stuck, unreached(vertices[3]))  # 23 units short, at the limits
    assert not LearningJob._dead_end(world, stuck, unreached(vertices[2]))  # where it is


def test_a_segment_learned_near_its_optimum_stays_within_a_step_of_it(arm7):
    from armature_rl.core.corridor import reach_corridor
    from armature_rl.core.segments import drain, learn_near_optimum_steps

    world = GridWorld(arm7)
    start = arm7.state_of_pose([60, -20, 0, 60, 0, 0, 0])
    goal_point = np.array(world.hand(arm7.state_of_pose([80, -30, 10, 70, 0, 0, 0]))) + [1.0, -0.5, 0.5]
    corridor = reach_corridor(world, start, goal_point, 2.0).search.world
    params = replace(load_params("fine"), episodes=40)
    goal = Goal(corridor, goal_point, params, radius=2.0)
    result = drain(learn_near_optimum_steps(corridor, start, goal, params, 0))
    optimum = planner.shortest_path(corridor, start, goal)
    assert result.reached and result.solver == "qlearning near the optimum"
    assert result.optimal_steps == optimum.steps and len(result.actions) >= optimum.steps
    near = world.poses_of(optimum.states)
    for pose in world.poses_of(result.states):
        assert np.abs(near - pose).max(axis=1).min() <= 10.0  # within one 10 degree step per joint
    assert all(s in corridor.allowed for s in result.states)


def test_a_chain_at_a_dead_end_starts_again_once_from_a_tracking_start(monkeypatch):
    # The wiring, on arm4 with too few episodes to reach: the first unreached segment at a dead end
    # makes the chain start again from the first tracking start, once; the figure records that start.
    world = GridWorld(load_rig("arm4"))
    figure = load_figure("quartercircle")
    nearest = world.nearest_state(figure.vertices(63.0)[0])[0]
    other = nearest + world.strides[0]
    calls = []
    monkeypatch.setattr(chaining, "tracking_starts", lambda *args: calls.append(args) or [nearest, other])
    monkeypatch.setattr(LearningJob, "_dead_end", staticmethod(lambda world, state, result: True))
    params = replace(load_params("tuned"), episodes=1, step_cap=2, restarts=0, backtracks=1, second_way="none")
    result = LearningJob(world, [Task(figure)], params).run()[0]
    assert not result.complete  # the second way is what the tuned preset adds; here, no reach
    assert len(calls) == 0  # only with the segments' second way (tuned's)
    params = replace(params, second_way="corridor")
    result = LearningJob(world, [Task(figure)], params).run()[0]
    assert len(calls) == 1 and result.start_state == other == result.segments[0].start_state


def test_a_blocks_hands_by_its_bones_are_the_chains_numbers_bit_for_bit(arm7):
    # world.GridWorld enters a chain's blocks by chain.Chain.grid_kinematics: whole blocks and those
    # cut by the grid's end, on arm7's 10 and 1 degree grids and on the metarig's 6-joint arm.
    rigs = [arm7, arm7.with_step(1.0), load_rig(str(ROOT / "bench" / "rigs" / "metarig_arm_l.json"))]
    for rig in rigs:
        world = GridWorld(rig)
        states = np.random.default_rng(3).integers(0, rig.state_count, 60).tolist() + [rig.state_count - 1]
        for state in states:
            _key, block_states, hands, index = world.locate(state)
            assert block_states[index] == state
            assert np.array_equal(hands, rig.forward_kinematics(world.poses_of(block_states)))
    assert arm7.chain.grid_kinematics([np.zeros(1)] * 6) is None  # not one value list per joint
