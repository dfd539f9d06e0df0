"""htm's domains as Gymnasium environments, so that other planners can be measured on exactly htm's tasks.

    import gymnasium as gym
    import stages.envs

    gym.register_envs(stages.envs)
    env = gym.make("htm/Wall-v0")
    observation, info = env.reset(seed=0)   # info["context_image"], info["goal_image"], info["task"]

Observations are the domain's uint8 (64, 64, 3) renders; actions the domain's own, in
[-action_bound, action_bound]^action_dim. An episode is one held-out task of the `test` split (the tasks
`htm evaluate` runs), drawn by the reset's seed or named with `options={"task": i}`; it ends when the
domain's distance to the goal falls under its success threshold (reward 1, else 0) and is truncated at
the domain's step limit.
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

from stages.domains import domain_names, domain_spec
from stages.envs.htm_env import HtmEnv

NAMESPACE = "htm"


def env_id(domain: str) -> str:
    """The Gymnasium id of a domain's environment: `htm/<Domain>-v0`."""
    return f"{NAMESPACE}/{domain.capitalize()}-v0"


def register_all() -> list[str]:
    """Registers every domain's environment (once); returns their ids."""
    ids = []
    for name in domain_names():
        ids.append(env_id(name))
        if ids[-1] not in registry:
            register(
                ids[-1],
                entry_point="stages.envs.htm_env:HtmEnv",
                kwargs={"domain": name},
                max_episode_steps=domain_spec(name).max_steps,
            )
    return ids


ENV_IDS = register_all()

__all__ = ["ENV_IDS", "HtmEnv", "env_id", "register_all"]
