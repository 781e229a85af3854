import numpy as np
import pytest

from dataclasses import replace

from armature_rl.core.params import LearningParams, load_params
from armature_rl.core.world import GridWorld, Goal


def test_action_digits_move_their_joint(arm4, world4):
    start = arm4.state_of_pose([40, 90, 120, 70])
    for action in range(8):
        coordinates = world4.coordinates(start)
        state = world4.step(start, coordinates, action)
        pose = np.array(arm4.pose_of_state(state)) - [40, 90, 120, 70]
        expected = np.zeros(4)
        expected[action // 2] = 10 if action % 2 == 0 else -10
        np.testing.assert_array_equal(pose, expected)
        assert world4.coordinates(state) == coordinates and world4.pose(state) == arm4.pose_of_state(state)


def test_moves_past_a_limit_leave_the_arm_in_place(arm4, world4):
    corner = arm4.state_of_pose([0, 180, 0, 150])
    for action, stays in ((1, True), (0, False), (2, True), (5, True), (6, True), (7, False)):
        state = world4.step(corner, world4.coordinates(corner), action)
        assert (state == corner) == stays, action
    assert [n == corner for n in world4.neighbours(corner)] == [False, True, True, False, False, True, True, False]


def test_walls_of_a_restricted_world_are_like_limits(arm4, world4):
    centre = arm4.state_of_pose([40, 90, 120, 70])
    allowed = [centre, world4.neighbours(centre)[0]]
    walled = world4.restricted(allowed, world4.hands_of(allowed))
    assert walled.neighbours(centre) == [allowed[1]] + [centre] * 7
    assert walled.hand(centre) == world4.hand(centre)


def test_lazy_hands_agree_with_the_whole_grid_bit_for_bit(arm4):
    world = GridWorld(arm4)
    every = arm4.hand_positions()
    for state in (0, 1, 12345, 75999, 40000):
        assert world.hand(state) == tuple(every[state])
    states = [3, 70000, 512]
    np.testing.assert_array_equal(world.hands_of(states), every[states])
    assert 0 < world.cached_states < arm4.state_count  # blocks around the states asked, not the grid


def test_nearest_state_is_the_exhaustive_one(arm4, world4):
    state = arm4.state_of_pose([30, 60, 100, 40])
    point = np.array(world4.hand(state)) + [0.0, 0.0, 0.5]
    every = arm4.hand_positions()
    nearest, distance = world4.nearest_state(point)
    assert nearest == int(np.argmin(np.linalg.norm(every - point, axis=1)))
    assert distance == pytest.approx(0.5) and not world4.limits_estimated
    assert arm4.with_step(1).state_count > 2_000_000 and GridWorld(arm4.with_step(1)).limits_estimated


def test_goal_region_reward_and_terminal(arm4, world4):
    point = np.array(world4.hand(arm4.state_of_pose([30, 60, 100, 40]))) + [0.0, 3.0, 0.0]
    plain = Goal(world4, point, LearningParams(tolerance=5.0, goal_reward=100.0))
    assert plain.radius == 5.0 and plain.grid_limit <= 3.0
    assert plain.is_terminal(5.0) and not plain.is_terminal(5.01)
    assert plain.reward(4.0) == 96.0 and plain.reward(6.0) == -6.0
    every = np.linalg.norm(arm4.hand_positions() - point, axis=1)
    for state in (0, 500, 30000, arm4.state_of_pose([30, 60, 100, 40])):
        d = plain.distance[state]
        assert d == pytest.approx(every[state])
        assert plain.rewards[state] == (100.0 - d if d <= 5.0 else -d)
        assert (state in plain.terminal) == (d <= 5.0)
    # With a slack the region shrinks to the grid limit plus the slack, never beyond the tolerance.
    tight = Goal(world4, point, LearningParams(tolerance=5.0, slack=0.5))
    assert tight.radius == pytest.approx(tight.grid_limit + 0.5)
    assert Goal(world4, point, LearningParams(tolerance=5.0, slack=100.0)).radius == 5.0
    # A posture term adds weight x the degrees from the reference pose to the cost.
    reference = arm4.pose_of_state(0)
    posture = Goal(world4, point, LearningParams(), radius=1.0, posture=(reference, 2.0))
    state = arm4.state_of_pose([10, 0, 0, 10])
    assert posture.cost(state) == pytest.approx(posture.distance[state] + 2.0 * 20)
    assert posture.rewards[state] == pytest.approx(-posture.cost(state))


def test_lazy_goal_tables_equal_whole_grid_tables_bit_for_bit(arm2, arm4):
    # The tables the engine built over the whole grid before it became lazy, and the lazy ones.
    for rig, point in ((arm2, (40.0, 30.0, 0.0)), (arm4, (10.0, -90.0, 63.0))):
        world = GridWorld(rig)
        params = LearningParams(tolerance=5.0, goal_reward=100.0, slack=2.0)
        goal = Goal(world, point, params)
        hands = rig.hand_positions()
        x, y, z = (np.ascontiguousarray(hands[:, k]) for k in range(3))
        whole = np.square(x - point[0])
        whole += np.square(y - point[1])
        whole += np.square(z - point[2])
        whole = np.sqrt(whole)
        assert goal.grid_limit == float(whole.min())
        states = range(0, rig.state_count, 1 if rig is arm2 else 37)
        assert [goal.distance[s] for s in states] == whole[list(states)].tolist()
        rewards = (-whole + 100.0 * (whole <= goal.radius)).tolist()
        assert [goal.rewards[s] for s in states] == [rewards[s] for s in states]
        coords = np.stack(np.unravel_index(np.arange(rig.state_count), rig.shape), axis=1)
        for state in list(states)[:50]:
            expected = []
            for action in range(rig.action_count):
                joint, direction = action // 2, 1 if action % 2 == 0 else -1
                moved = coords[state].copy()
                moved[joint] += direction
                inside = 0 <= moved[joint] < rig.shape[joint]
                expected.append(int(np.ravel_multi_index(moved, rig.shape)) if inside else state)
            assert world.neighbours(state) == expected


def test_a_goal_asked_for_a_wall_says_key_error_not_recursion(arm4, world4):
    # `write "HI" --letter-height 60 --line-width 300` once died with a RecursionError here: the
    # wall is in a block the corridor holds, so filling the block never enters it.
    centre = arm4.state_of_pose([40, 90, 120, 70])
    wall = world4.neighbours(centre)[0]  # the same block of 4 steps per joint as the centre
    walled = world4.restricted([centre], world4.hands_of([centre]))
    goal = Goal(walled, world4.hand(centre), LearningParams(), radius=1.0)
    assert goal.distance[centre] == 0.0
    with pytest.raises(KeyError):
        goal.distance[wall]


def _walk_the_index(world: GridWorld, states: list, rng: np.random.Generator, steps: int) -> None:
    """Random walks through the compact ids, each step checked against `GridWorld.step`; then every
    next id worked out so far checked against it too."""
    index = world.index
    for start in states:
        here, state, coordinates = index.id_of(start), start, world.coordinates(start)
        for action in rng.integers(0, world.action_count, steps).tolist():
            there = index.next_ids[here * world.action_count + action]
            if there < 0:
                there = index.resolve(here, action)
            state = world.step(state, coordinates, action)
            assert index.states[there] == state and index.id_of(state) == there
            here = there
    for ident in range(index.count):
        expected = world.neighbours(index.states[ident])
        for action, there in enumerate(index.next_ids[ident * world.action_count:(ident + 1) * world.action_count]):
            assert there == -1 or index.states[there] == expected[action], (ident, action)


def test_the_learners_ids_move_as_the_world_does(arm2, arm4):
    rng = np.random.default_rng(5)
    # Wide blocks (4 steps per joint), entered in random order from far apart, the grid's ends
    # included: moves into a block are filled in when it is entered, whichever came first.
    _walk_the_index(GridWorld(arm4), [0, arm4.state_count - 1, arm4.state_of_pose([40, 90, 120, 70])], rng, 3000)
    _walk_the_index(GridWorld(arm2), [0, 5], rng, 500)
    # Every block entered, in random order: each move between two blocks is filled in by whichever
    # block came second, so none is left to work out.
    for rig in (arm2, arm4):
        world = GridWorld(rig)
        for state in rng.permutation(rig.state_count).tolist():
            world.index.id_of(state)
        assert world.index.count == rig.state_count and min(world.index.next_ids) >= 0
        _walk_the_index(world, [], rng, 0)
    # A world with walls: a corridor of the states within 2 steps of a line through the grid.
    world = GridWorld(arm4)
    line = [arm4.state_of_pose([40 + 10 * k, 90, 120 - 10 * k, 70]) for k in range(5)]
    coords = np.stack(np.unravel_index(line, arm4.shape), axis=1)
    box = np.stack(np.meshgrid(*[np.arange(-2, 3)] * 4, indexing="ij"), -1).reshape(-1, 4)
    near = (coords[:, None, :] + box[None]).reshape(-1, 4)
    near = near[(near >= 0).all(axis=1) & (near < np.array(arm4.shape)).all(axis=1)]
    allowed = np.unique(np.ravel_multi_index(near.T, arm4.shape))
    allowed = allowed[rng.random(len(allowed)) < 0.8]  # holes: walls inside the blocks too
    allowed = np.union1d(allowed, line)
    walled = world.restricted(allowed, world.hands_of(allowed))
    _walk_the_index(walled, line, rng, 3000)
    assert set(walled.index.states.tolist()) <= set(allowed.tolist())
    # Narrow blocks (a chain of seven joints): an id per state, every move worked out when taken.
    from armature_rl.core.rig_file import load_rig
    from pathlib import Path
    arm7 = load_rig(str(Path(__file__).resolve().parents[2] / "bench" / "rigs" / "arm7.json"))
    seven = GridWorld(arm7)
    assert not seven.index.wide
    _walk_the_index(seven, [seven.rig.state_of_pose([j.minimum for j in arm7.joints])], rng, 500)


def test_a_wide_corridor_up_to_its_bound_has_positional_ids_and_learns_as_with_entered_blocks(monkeypatch):
    """arm4's fine corridors (wide blocks) take their positions as ids up to `POSITIONAL_WIDE_MAX`
    states; past it they enter their blocks as the learner reaches them: the same segment either way."""
    from armature_rl.core import state_tables
    from armature_rl.core.corridor import box_states, filled
    from armature_rl.core.rig_file import load_rig
    from armature_rl.core.segments import learn_segment

    rig = load_rig("arm4", step=1.0)
    world = GridWorld(rig)
    ends = np.array([[10.0, 20.0, 30.0, 40.0], [22.0, 31.0, 41.0, 60.0]])
    states = box_states(world, filled(ends, rig.steps), 2)
    params = replace(load_params("tuned"), tolerance=2.0).validate()
    start, point = rig.state_of_pose(ends[0]), world.hand(rig.state_of_pose(ends[1]))
    results = []
    for bound in (state_tables.POSITIONAL_WIDE_MAX, len(states) - 1):
        monkeypatch.setattr(state_tables, "POSITIONAL_WIDE_MAX", bound)
        corridor = world.restricted(states, world.hands_of(states))
        assert corridor.index.wide and corridor.index.positional == (bound >= len(states))
        result = learn_segment(corridor, start, Goal(corridor, point, params, radius=2.0), params, seed=3)
        results.append((result.actions, result.states, result.reached, result.error, result.train_steps))
        assert (corridor.index.count == len(states)) == (bound >= len(states))
    assert results[0] == results[1] and results[0][2] and len(results[0][0]) >= 5


def test_on_a_narrow_corridor_the_ids_are_its_positions_and_learning_is_unchanged():
    """A corridor of narrow blocks (a seven-joint arm) gives its states positional ids and its move
    table as the learner's moves; a segment learned so is the one learned with ids made state by state
    (the corridor's arrays set aside), move for move, with the same goal numbers."""
    from pathlib import Path

    from armature_rl.core.corridor import box_states, filled
    from armature_rl.core.rig_file import load_rig
    from armature_rl.core.segments import learn_segment

    rig = load_rig(str(Path(__file__).resolve().parents[2] / "bench" / "rigs" / "arm7.json"))
    world = GridWorld(rig)
    ends = np.array([[20.0, -30.0, 10.0, 20.0, 40.0, 60.0, 0.0], [40.0, -10.0, 30.0, 40.0, 40.0, 60.0, 0.0]])
    states = box_states(world, filled(ends, rig.steps), 1)
    params = replace(load_params("tuned"), tolerance=2.0).validate()
    start, point = rig.state_of_pose(ends[0]), world.hand(rig.state_of_pose(ends[1]))
    results = []
    for positional in (True, False):
        corridor = world.restricted(states, world.hands_of(states))
        if not positional:
            corridor.corridor = None  # ids made state by state, moves worked out one at a time
        goal = Goal(corridor, point, params, radius=2.0)
        assert corridor.index.positional is positional
        if positional:
            assert corridor.index.count == len(states)
            assert [corridor.index.id_of(int(s)) for s in np.sort(states)[:50:7]] == list(range(0, 50, 7))
            with pytest.raises(KeyError):
                corridor.index.id_of(int(states.min()) - 1)  # below the corridor's first state: a wall
        result = learn_segment(corridor, start, goal, params, seed=3)
        results.append((result.actions, result.states, result.reached, result.error, result.train_steps))
    assert results[0] == results[1]
    assert results[0][2] and len(results[0][0]) >= 5  # it reached the goal, several moves away


def test_a_coarse_grid_is_made_once_per_step_and_the_job_checks_its_vertices_there(arm4):
    """`GridWorld.on_grid`: the corridor method's coarse world is one per step, so what a caller found
    on it (a chain's placement of its figures) is the job's: the grid limits are not searched again."""
    from armature_rl.drawing.figures import load_figure
    from armature_rl.drawing.job import LearningJob
    from armature_rl.drawing.tasks import Task

    fine = GridWorld(arm4.with_step(1.0))
    coarse = fine.on_grid(10.0)
    assert fine.on_grid(10.0) is coarse and fine.on_grid(5.0) is not coarse
    assert coarse.rig == arm4.with_step(10.0) and coarse is not fine and coarse.allowed is None
    coarse.grid_limits(load_figure("hline").vertices(arm4.board_z))  # as a chain's placement does
    found = dict(coarse._limits)
    job = LearningJob(fine, [Task(load_figure("hline"))], load_params("fine"), seed=0)
    assert job.coarse_world is coarse and coarse._limits == found  # nothing new to search
    # At the world's own step it is still a world of its own: the learners' ids are per world.
    assert fine.on_grid(1.0) is not fine and fine.on_grid(1.0).rig == fine.rig


@pytest.mark.parametrize("source", ["arm7", "metarig arm"])
def test_a_narrow_blocks_state_gets_its_blocks_goal_numbers_bit_for_bit(source):
    """On narrow blocks a learner's state gets its own distance, reward and terminal flag (Python
    floats, `GoalTables.fill_id`) instead of its whole block's: the same numbers bit for bit as the
    block's (`GoalTables._numbers`, which the planner and the greedy walk read), for goal rewards of either
    sign and a region that holds some of the states; with a posture term, the block's numbers."""
    from pathlib import Path

    from armature_rl.core.rig_file import load_rig

    rigs = Path(__file__).resolve().parents[2] / "bench" / "rigs"
    rig = load_rig(str(rigs / ("arm7.json" if source == "arm7" else "metarig_arm_l.json")))
    rng = np.random.default_rng(5)
    for goal_reward, posture in ((100.0, None), (-3.5, None), (100.0, (np.zeros(len(rig.joints)), 0.25))):
        world = GridWorld(rig)
        assert not world.index.wide and world.corridor is None
        states = rng.integers(0, rig.state_count, 300)
        point = world.hand(int(states[0]))
        params = LearningParams(tolerance=30.0, goal_reward=goal_reward)
        goal = Goal(world, point, params, radius=30.0, posture=posture)
        tables = goal.distance
        ids = [world.index.id_of(int(s)) for s in states]
        tables.grow(world.index.count)
        for ident in ids:
            tables.fill_id(world.index, ident)
        assert (len(tables._blocks) > 0) == (posture is not None)  # per state, no block's numbers made
        for state, ident in zip(states.tolist(), ids):
            key, block, hands, at = world.locate(state)
            distances, rewards, inside = tables._numbers(block, hands)
            assert tables.id_distances[ident] == distances[at] and tables.id_rewards[ident] == rewards[at]
            assert bool(tables.id_terminal[ident]) == bool(inside[at])
            assert np.float64(tables.id_rewards[ident]).tobytes() == rewards[at].tobytes()  # -0.0 too
        assert any(tables.id_terminal) and not all(tables.id_terminal)
