"""Two-limb tasks: a limb's reach learned in a corridor, and the timeline on which limbs arrive together."""

from __future__ import annotations

import numpy as np
import pytest

from armature_rl.core.actions import replay
from armature_rl.common.errors import ArmatureRLError
from armature_rl.core.params import load_params
from armature_rl.core.rig_file import load_rig
from armature_rl.limbs.two_limbs import CorridorReachJob, arrival_starts, corridor_reach, learn_reaches, reach_params
from armature_rl.core.world import GridWorld


def test_arrival_starts_make_every_limb_end_on_one_frame():
    starts, meet = arrival_starts([24, 10, 0], 3, 5)
    assert meet == 5 + 3 * 24
    assert [start + 3 * count for start, count in zip(starts, [24, 10, 0])] == [meet] * 3


def test_a_reach_across_the_arm_is_learned_in_its_corridor_and_replays():
    rig = load_rig("arm4")
    params = reach_params(load_params("fine"))
    assert params.grid_step == 10 and params.slack is None
    start = [0.0, 90.0, 0.0, 100.0]
    goal = np.asarray(GridWorld(rig).hand(rig.state_of_pose([40.0, 30.0, 20.0, 60.0])))
    result = corridor_reach(GridWorld(rig), start, goal, params, seed=0)
    segment, = result.segments
    assert segment.reached and result.corridor_states < rig.state_count / 10
    _poses, hand = replay(rig, start, segment.actions)
    assert np.linalg.norm(hand[-1] - goal) <= params.tolerance


def test_a_goal_out_of_reach_is_refused_with_how_far():
    rig = load_rig("arm4")
    with pytest.raises(ArmatureRLError, match="out of reach of rig 'arm4': the nearest the hand comes is"):
        corridor_reach(GridWorld(rig), [0.0, 90.0, 0.0, 100.0], [0.0, 0.0, 400.0], reach_params(load_params("tuned")))


def test_each_limb_gets_a_record_named_after_it():
    rig = load_rig("arm4")
    world = GridWorld(rig)
    goals = [world.hand(rig.state_of_pose(p)) for p in ([40.0, 30.0, 20.0, 60.0], [20.0, 60.0, 10.0, 80.0])]
    left, right = learn_reaches([("clap left", rig, [0.0, 90.0, 0.0, 100.0], goals[0]),
                                 ("clap right", rig, [0.0, 90.0, 0.0, 100.0], goals[1])],
                                reach_params(load_params("tuned")))
    assert (left.record["figure"]["name"], right.record["figure"]["name"]) == ("clap left", "clap right")
    assert left.reached and right.reached
    # Each record replays to a hand within its goal region.
    for limb, goal in ((left, goals[0]), (right, goals[1])):
        _poses, hand = replay(rig, limb.record["start_pose"], limb.record["actions"])
        assert np.linalg.norm(hand[-1] - np.asarray(goal)) <= limb.record["segments"][0]["goal_radius"] + 1e-9


def test_the_corridor_reach_job_is_a_learning_job_of_one_slice():
    rig = load_rig("arm4")
    world = GridWorld(rig)
    goal = world.hand(rig.state_of_pose([40.0, 30.0, 20.0, 60.0]))
    job = CorridorReachJob(world, [0.0, 90.0, 0.0, 100.0], goal, reach_params(load_params("tuned")))
    assert job.progress == 0.0 and not job.results
    result, = job.run()
    assert job.finished and job.progress == 1.0 and job.started == ["reach"]
    assert result.complete and result.segments[0].reached
    with pytest.raises(ArmatureRLError, match="out of reach"):
        CorridorReachJob(world, [0.0, 90.0, 0.0, 100.0], [0.0, 0.0, 400.0], reach_params(load_params("tuned")))
