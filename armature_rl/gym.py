"""``import armature_rl.gym`` (and ``gymnasium.make("armature_rl.gym:ArmatureRL/Reach-v0")``), as
before the engine had rooms: the environments live in `research.gym`."""

from .research.gym import *  # noqa: F401,F403  (registers both ids)
from .research.gym import ArmatureEnv, FIGURE_ID, REACH_ID, figure_env, reach_env, register_envs  # noqa: F401
