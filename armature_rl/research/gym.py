"""The thesis's MDP as Gymnasium environments: ``ArmatureRL/Reach-v0`` and ``ArmatureRL/Figure-v0``.

For research and teaching, outside what Blender loads: this module needs
``gymnasium`` (``pip install gymnasium``), which the extension never imports.
Importing it registers both ids, so ``gymnasium.make("ArmatureRL/Figure-v0")``
works after ``import armature_rl.gym`` (or in one call,
``gymnasium.make("armature_rl.gym:ArmatureRL/Figure-v0")``).

The MDP is the engine's, not a copy of it: states, moves and walls are
`world.GridWorld`'s (``step``), rewards and the terminal test a `world.Goal`'s
tables, so the env's transitions are the learner's bit for bit.

- Observation: the grid index of each joint, ``MultiDiscrete(rig.shape)``
  (pose = minimum + index * step; the pose in degrees is in the info), or with
  ``goal_in_obs`` a ``Dict`` of it (``"joints"``) and the goal point
  (``"goal"``, the thesis frame).
- Actions: ``Discrete(2 * joints)``, the digit rule of `actions.action_move`
  (action k moves joint k // 2 one step, up when k is even); a move past a
  limit leaves the arm where it is, as in learning.
- Reward: the thesis's, minus the hand's distance to the goal, plus the
  preset's ``goal_reward`` on entering the goal region (0 with ``thesis``).
- End: ``terminated`` when the hand enters the goal region (of the figure's
  last vertex: with ``chain`` the goal moves on to the next vertex when one is
  reached, as sec. 6.2 chains segments), ``truncated`` after ``step_cap`` steps
  of the current segment (the engine's episode cap).
- ``reset(seed=..., options=...)``: options ``segment`` (the vertex k whose
  segment k -> k + 1 to start on), ``start_pose`` (degrees, on the grid) or
  ``start_state`` (the engine's state index), and for a reach ``goal`` (x, y,
  z).  A reach with no goal draws a reachable one (a random grid pose's hand)
  from the env's generator, so a seed gives the same goal again.
"""

from __future__ import annotations

from collections import OrderedDict
from typing import Any, Sequence

import numpy as np

from ..common.errors import ArmatureRLError
from ..drawing.figures import Figure, load_figure
from ..drawing.budget import check_reachable
from ..core.params import LearningParams, load_params
from ..core.rig import Rig
from ..core.rig_file import load_rig
from ..core.world import GridWorld, Goal

try:
    import gymnasium
    from gymnasium import spaces
except ImportError:  # the optional extra: say how to get it, not where the import failed
    raise ImportError("armature_rl.gym needs gymnasium, an optional extra the extension does not ship: "
                      "pip install gymnasium (tested with 1.4)") from None

REACH_ID = "ArmatureRL/Reach-v0"
FIGURE_ID = "ArmatureRL/Figure-v0"
RENDER_SIZE = 240  # each of the two views is this many pixels square
# Goals whose tables a reach env keeps, the least recently used dropped beyond: a random goal per
# episode kept them all (922 MiB after 300,000 steps of arm4); a figure keeps all its vertices'.
KEPT_GOALS = 64


def make_world(rig: str | Rig, params: LearningParams, limits: dict | None = None) -> GridWorld:
    """The grid world of a rig preset, a rig JSON file or a `Rig`, on the params' grid step (if any);
    ``limits`` the dict it keeps its grid limits in (point -> (nearest state, distance)), as the sweep's."""
    if isinstance(rig, Rig):
        chosen = rig.with_step(params.grid_step) if params.grid_step else rig
    else:
        chosen = load_rig(str(rig), step=params.grid_step)
    return GridWorld(chosen, None, ({}, {} if limits is None else limits))


def env_params(preset: str | LearningParams, **overrides: Any) -> LearningParams:
    """A preset (its name or the params) with the env's options given (not None) over it, validated."""
    params = preset if isinstance(preset, LearningParams) else load_params(str(preset))
    given = {key: value for key, value in overrides.items() if value is not None}
    return LearningParams.from_dict(params.to_dict() | given).validate()


class ArmatureEnv(gymnasium.Env):
    """One rig's grid MDP toward a chain of goal points (a reach: one goal; a figure: its vertices)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 12}

    def __init__(self, rig: str | Rig = "arm4", figure: str | Figure | None = None,
                 goal: Sequence[float] | None = None, start_pose: Sequence[float] | None = None,
                 preset: str | LearningParams = "thesis", grid_step: float | None = None,
                 step_cap: int | None = None, tolerance: float | None = None, goal_reward: float | None = None,
                 chain: bool = True, goal_in_obs: bool = False, render_mode: str | None = None):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ArmatureRLError(f"render_mode {render_mode!r} is not supported: use 'rgb_array' or None")
        self.params = env_params(preset, grid_step=grid_step, step_cap=step_cap, tolerance=tolerance,
                                 goal_reward=goal_reward)
        # The grid limits are the env's to fill: a random goal's is known (its own grid pose, at 0), where
        # a search would cost 0.4 s on arm7 (IK from many starts); dropped with their goals (`goal_of`).
        self._limits: dict = {}
        self.world = make_world(rig, self.params, self._limits)
        self.rig = self.world.rig
        self.figure = load_figure(figure) if isinstance(figure, str) else figure
        self.chain, self.goal_in_obs, self.render_mode = bool(chain), bool(goal_in_obs), render_mode
        self._fixed_goal = None if goal is None else self._point(goal, "goal")
        self._start_pose = None if start_pose is None else tuple(float(a) for a in start_pose)
        if self._start_pose is not None:
            self.rig.state_of_pose(self._start_pose)  # refuses a pose off the grid now, not at reset
        self.vertices = self._figure_vertices()
        # goal point -> its engine Goal, most recently used last: their tables fill as states are met
        self._goals: OrderedDict = OrderedDict()
        self.kept_goals = max(KEPT_GOALS, 0 if self.vertices is None else len(self.vertices))
        if self._fixed_goal is not None:
            self.goal_of(self._fixed_goal)  # refuses a goal out of reach now, not at reset
        self.action_space = spaces.Discrete(self.world.action_count)
        joints = spaces.MultiDiscrete(np.array(self.world.shape, dtype=np.int64))
        bound = 2.0 * self.rig.reach + (abs(self.rig.board_z) if self.rig.board_z is not None else 0.0)
        self.observation_space = spaces.Dict({"joints": joints, "goal": spaces.Box(-bound, bound, (3,), np.float64)}) \
            if self.goal_in_obs else joints
        self._points: list = []
        self._state, self._coords, self._segment, self._taken, self._trail = 0, [], 0, 0, []

    # -- setup --------------------------------------------------------------------------------
    def _point(self, value: Sequence[float], what: str) -> tuple:
        point = tuple(float(v) for v in value)
        if len(point) != 3 or not all(np.isfinite(point)):
            raise ArmatureRLError(f"a {what} is three finite numbers x, y, z; got {list(value)!r}")
        return point

    def _figure_vertices(self) -> np.ndarray | None:
        if self.figure is None:
            return None
        if self.rig.board_z is None:
            raise ArmatureRLError(f"rig {self.rig.id!r} has no board (board_z): it has reach tasks only "
                                  f"({REACH_ID})")
        figure = self.figure.with_spacing(self.params.vertex_spacing) if self.params.vertex_spacing else self.figure
        return figure.vertices(self.rig.board_z)

    def goal_of(self, point: Sequence[float]) -> Goal:
        """The engine's `Goal` of a point under the env's params, kept for the `kept_goals` points
        used last; a point no grid pose reaches within the tolerance is refused, as by ``reach``."""
        key = tuple(float(c) for c in point)
        goal = self._goals.get(key)
        if goal is None:
            goal = Goal(self.world, key, self.params)
            check_reachable(self.world, "reach", [key], [goal.grid_limit], self.params.tolerance, 2)
            self._goals[key] = goal
            while len(self._goals) > self.kept_goals:
                self._limits.pop(self._goals.popitem(last=False)[0], None)
        else:
            self._goals.move_to_end(key)
        return goal

    # -- the API ---------------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[Any, dict]:
        super().reset(seed=seed)
        options = dict(options or {})
        self._points = self._reset_points(options)
        self._segment = int(options.get("segment", 0))
        if not 0 <= self._segment < len(self._points) - 1:
            raise ArmatureRLError(f"segment {self._segment} is not one of this task's "
                                  f"0..{len(self._points) - 2}")
        self._state = self._reset_state(options)
        self._coords = self.world.coordinates(self._state)
        self._taken = 0
        self._trail = [self.world.hand(self._state)]
        goal = self._goal()
        return self._observation(), self._info(goal.is_terminal(goal.distance[self._state]))

    def _reset_points(self, options: dict) -> list:
        """The task's points: the start's hand (a reach) or the first vertex, then the goals."""
        if self.vertices is not None:
            if "goal" in options:
                raise ArmatureRLError(f"{FIGURE_ID} draws its figure's vertices; a goal is for {REACH_ID}")
            return [tuple(v) for v in self.vertices.tolist()]
        goal = options.get("goal", self._fixed_goal)
        if goal is None:  # a reachable goal from the env's generator: the hand of a random grid pose
            coords = [int(self.np_random.integers(count)) for count in self.world.shape]
            state = int(np.dot(coords, self.world.strides))
            goal = tuple(float(c) for c in self.world.hand(state))
            self._limits.setdefault(goal, (state, 0.0))  # its own pose reaches it: no search
        return [None, self._point(goal, "goal")]

    def _reset_state(self, options: dict) -> int:
        if "start_state" in options:
            state = int(options["start_state"])
            if not 0 <= state < self.world.state_count:
                raise ArmatureRLError(f"start_state {state} is not one of the grid's 0..{self.world.state_count - 1}")
            return state
        pose = options.get("start_pose", self._start_pose)
        if pose is not None:
            return self.rig.state_of_pose(pose)
        if self.vertices is not None:  # sec. 6.2: the grid pose nearest the segment's first vertex
            return self.world.nearest_state(self._points[self._segment])[0]
        return self.rig.state_of_pose([j.minimum for j in self.rig.joints])  # the reach command's default

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict]:
        if not self.action_space.contains(action):
            raise ArmatureRLError(f"action {action!r} is not one of 0..{self.world.action_count - 1}")
        if not self._points:
            raise ArmatureRLError("call reset() before step()")
        self._state = self.world.step(self._state, self._coords, int(action))
        self._taken += 1
        self._trail.append(self.world.hand(self._state))
        goal = self._goal()
        distance = goal.distance[self._state]  # fills the state's block of the goal's tables
        reward = float(goal.rewards[self._state])
        reached = self._state in goal.terminal
        terminated = reached and (not self.chain or self._segment == len(self._points) - 2)
        if reached and not terminated:  # sec. 6.2: on to the next vertex from here
            self._segment += 1
            self._taken = 0
        truncated = not terminated and self._taken >= self.params.step_cap
        info = self._info(reached)
        info["distance"] = float(distance)  # to the goal the reward was of, before any move on
        return self._observation(), reward, terminated, truncated, info

    def _goal(self) -> Goal:
        return self.goal_of(self._points[self._segment + 1])

    def _observation(self) -> Any:
        joints = np.array(self._coords, dtype=np.int64)
        if self.goal_in_obs:
            return {"joints": joints, "goal": np.array(self._points[self._segment + 1], dtype=np.float64)}
        return joints

    def _info(self, reached: bool) -> dict:
        goal = self._goal()
        return {"state": self._state, "pose": np.array(self.world.pose(self._state)),
                "hand": np.array(self.world.hand(self._state)), "goal": goal.point,
                "goal_radius": goal.radius, "distance": float(goal.distance[self._state]),
                "segment": self._segment, "segments": len(self._points) - 1, "reached": bool(reached)}

    def joint_points(self) -> np.ndarray:
        """The arm's joints now, shoulder first, hand last (n + 1, 3), in the thesis frame: a DH rig's
        frames' origins, a chain's bone heads and its end effector."""
        pose = np.array([self.world.pose(self._state)])
        if self.rig.chain is None:
            return self.rig.dh_frames(pose)[0][:, :3, 3]
        chain = self.rig.chain
        # `Chain.end_of_rotations`' walk, keeping each bone's head on the way (root space, then the base).
        rotation, origin, heads = np.eye(3), np.zeros(3), []
        for bone, local in zip(chain.bones, chain.bone_rotations(pose)):
            rest = np.asarray(bone.rest, dtype=float)
            origin = origin + rotation @ rest[:3, 3]
            rotation = rotation @ (rest[:3, :3] @ local[0])
            heads.append(origin)
        heads.append(origin + rotation @ np.asarray(chain.end, dtype=float))
        base = chain.base_matrix()
        return np.array(heads) @ base[:3, :3].T + base[:3, 3]

    def render(self) -> np.ndarray | None:
        if self.render_mode != "rgb_array":
            return None
        from .gym_render import draw_views

        joints = self.joint_points()
        goals = [p for p in self._points if p is not None] or [(0.0, 0.0, 0.0)]  # none before the first reset
        current = self._points[self._segment + 1] if self._points else goals[0]
        return draw_views(RENDER_SIZE, self.rig.reach, self.rig.board_z, joints,
                          np.array(self._trail or [self.world.hand(self._state)]), np.array(goals), current,
                          None if self.figure is None else self.figure.outline())


def reach_env(**kwargs: Any) -> ArmatureEnv:
    """`ArmatureEnv` as a reach task (sec. 5.3): one goal, given or drawn at each reset."""
    if kwargs.get("figure") is not None:
        raise ArmatureRLError(f"{REACH_ID} reaches a goal; draw a figure with {FIGURE_ID}")
    return ArmatureEnv(**kwargs)


def figure_env(figure: str | Figure = "circle", **kwargs: Any) -> ArmatureEnv:
    """`ArmatureEnv` as a figure (sec. 6.2): the vertices as goals, one after another."""
    if kwargs.get("goal") is not None:
        raise ArmatureRLError(f"{FIGURE_ID} draws its figure's vertices; a goal is for {REACH_ID}")
    return ArmatureEnv(figure=figure, **kwargs)


def register_envs() -> None:
    """Register both ids with gymnasium (once; the entry points are these callables, so the ids work
    whatever name this package is imported under)."""
    for env_id, entry in ((REACH_ID, reach_env), (FIGURE_ID, figure_env)):
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=entry)


register_envs()
