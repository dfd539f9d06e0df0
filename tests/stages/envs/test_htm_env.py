"""htm's domains as Gymnasium environments: Gymnasium's own checker, and the tasks htm evaluates."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import stages.envs
from stages.data.tasks import held_out_task, render_task
from stages.domains import domain_names, domain_spec, make_domain

gym.register_envs(stages.envs)


@pytest.mark.parametrize("name", domain_names())
def test_every_domain_passes_gymnasiums_environment_checker(name: str) -> None:
    env = gym.make(stages.envs.env_id(name))
    try:
        check_env(env.unwrapped, skip_render_check=False)
        assert env.spec is not None and env.spec.max_episode_steps == domain_spec(name).max_steps
    finally:
        env.close()


def test_an_episode_is_the_held_out_task_htm_evaluates_and_reaching_the_goal_ends_it() -> None:
    env = gym.make("htm/Wall-v0")
    observation, info = env.reset(seed=0, options={"task": 3})
    domain = make_domain("wall")
    task = held_out_task(domain, "test", 3)
    context, start, goal = render_task(domain, task)
    domain.close()
    assert info["task"] == 3
    assert np.array_equal(observation, start) and np.array_equal(info["goal_image"], goal)
    assert np.array_equal(info["context_image"], context)
    assert info["distance"] == pytest.approx(float(np.hypot(*(task.goal - task.start))), abs=1e-5)
    env.close()


def test_the_step_towards_the_goal_is_rewarded_only_on_arrival() -> None:
    env = gym.make("htm/Wall-v0").unwrapped
    env.reset(seed=0, options={"task": 0})
    task = env._task
    env.simulator.reset(task.context, task.goal)
    _, reward, terminated, truncated, info = env.step(np.zeros(2, np.float32))
    assert reward == 1.0 and terminated and not truncated and info["distance"] < 0.24
    env.reset(seed=0, options={"task": 0})
    _, reward, terminated, _, info = env.step(np.zeros(2, np.float32))
    assert reward == 0.0 and not terminated and info["distance"] > 0.24
    env.close()


def test_the_same_seed_draws_the_same_task() -> None:
    env = gym.make("htm/Obstacle-v0")
    first = env.reset(seed=7)[1]["task"]
    assert env.reset(seed=7)[1]["task"] == first and 0 <= first < 20
    env.close()
