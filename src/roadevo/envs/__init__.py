"""Other APIs onto the same simulation: Gymnasium environments.

``import roadevo`` registers ``roadevo/RoadFollowing-v0`` (when gymnasium is installed):

    import gymnasium as gym
    import roadevo

    env = gym.make("roadevo/RoadFollowing-v0", scene=2)          # RoadFollowingEnv
    envs = gym.make_vec("roadevo/RoadFollowing-v0", num_envs=1024)  # RoadFollowingVectorEnv

``gym.make("roadevo:roadevo/RoadFollowing-v0")`` imports roadevo itself. The modules are
imported only when an environment is made.
"""

from __future__ import annotations

import importlib.util

ENV_ID = "roadevo/RoadFollowing-v0"
MAX_EPISODE_STEPS = 180
"""The registered episode length: the paper's trial length (``TrialSettings().max_steps``; a test
checks that they agree, so that this module need not import the engine)."""


def register_envs() -> bool:
    """Register :data:`ENV_ID` with Gymnasium (once); False when gymnasium is not installed."""
    if importlib.util.find_spec("gymnasium") is None:
        return False
    from gymnasium.envs.registration import register, registry

    if ENV_ID not in registry:
        register(
            id=ENV_ID,
            entry_point="roadevo.envs.gymnasium_env:RoadFollowingEnv",
            vector_entry_point="roadevo.envs.vector_env:RoadFollowingVectorEnv",
            max_episode_steps=MAX_EPISODE_STEPS,
        )
    return True
