from armature_rl.params import LearningParams
from armature_rl.planner import shortest_path
from armature_rl.segments import learn_segment
from armature_rl.world import GridWorld, Goal


def test_breadth_first_search_is_exact_on_a_small_grid(arm2):
    world = GridWorld(arm2)
    start = arm2.state_of_pose([0, 0])
    goal_state = arm2.state_of_pose([50, 30])
    goal = Goal(world, world.hands[goal_state], LearningParams(tolerance=1e-6))
    actions, path = shortest_path(world, start, goal)
    # Only the goal pose is within 1e-6, and the grid is a lattice: 5 + 3 moves.
    assert len(actions) == 8 and path[0] == start and path[-1] == goal_state
    assert sorted(actions) == sorted("00000" + "222")


def test_no_path_when_no_grid_pose_is_in_the_region(arm2):
    world = GridWorld(arm2)
    goal = Goal(world, (500.0, 0.0, 0.0), LearningParams(tolerance=1.0))
    assert shortest_path(world, 0, goal) is None
    here = Goal(world, world.hands[7], LearningParams(tolerance=0.0))
    assert shortest_path(world, 7, here) == ("", [7])


def test_learned_path_reaches_and_is_no_shorter_than_the_optimum(world4, arm4):
    start = arm4.state_of_pose([0, 90, 10, 100])
    point = world4.hands[arm4.state_of_pose([0, 110, 30, 80])] + [1.0, 0.0, 0.0]
    params = LearningParams(gamma=0.9, goal_reward=100, episodes=200)
    result = learn_segment(world4, start, point, params, 0)
    assert result.reached and result.error <= 5.0
    assert len(result.actions) >= result.optimal_steps
    actions, path = shortest_path(world4, start, Goal(world4, point, params))
    assert len(actions) == result.optimal_steps and path[0] == start
    assert world4.distances(point)[path[-1]] <= 5.0
