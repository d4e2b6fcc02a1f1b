"""Gymnasium's environment checker on the single environment, and the same checks by hand on the
vector one (Gymnasium has no checker for vector environments)."""

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import snake_gym


@pytest.mark.parametrize("kwargs", [{}, {"modules": 11, "faults": "thesis"}, {"modules": 5, "course": "arc:4"}])
def test_the_single_environment_passes_gymnasiums_checker(kwargs):
    env = gymnasium.make("snake_gym/Crawl-v0", **kwargs)
    check_env(env.unwrapped, skip_render_check=True)
    modules = kwargs.get("modules", 9)
    assert env.observation_space.shape == (6 * modules - 3,) and env.action_space.shape == (modules - 1,)


def test_make_vec_gives_the_rust_vector_environment():
    env = gymnasium.make_vec("snake_gym/Crawl-v0", num_envs=3, vectorization_mode="vector_entry_point", modules=5)
    assert isinstance(env, snake_gym.SnakeVecEnv)
    assert env.observation_space.shape == (3, 27) and env.action_space.shape == (3, 4)


def test_the_vector_environment_keeps_to_its_spaces_and_its_seeds():
    env = snake_gym.SnakeVecEnv(4, modules=9, randomise=1.0, copy=True)
    assert env.single_observation_space.shape == (51,) and env.single_action_space.shape == (8,)
    assert env.metadata["autoreset_mode"] == gymnasium.vector.AutoresetMode.NEXT_STEP
    first, info = env.reset(seed=7)
    again, _ = env.reset(seed=7)
    other, _ = env.reset(seed=8)
    np.testing.assert_array_equal(first, again)
    assert not np.array_equal(first, other)
    assert first in env.observation_space and first.dtype == np.float32
    # Environment i starts from seed + i: rows differ, and row 1 of seed 7 is row 0 of seed 8.
    np.testing.assert_array_equal(first[1], other[0])
    env.action_space.seed(0)
    actions = env.action_space.sample()
    env.reset(seed=7)
    a = env.step(actions)
    env.reset(seed=7)
    b = env.step(actions)
    for x, y in zip(a[:4], b[:4]):
        np.testing.assert_array_equal(x, y)
    assert a[0] in env.observation_space
    assert a[1].dtype == np.float64 and a[2].dtype == np.bool_ and a[3].dtype == np.bool_
    # copy=True: what a step returned is not overwritten by the next.
    kept = a[0].copy()
    env.step(actions)
    np.testing.assert_array_equal(a[0], kept)
    env.close()


def test_next_step_autoreset_resets_without_applying_the_action(sine_actions):
    env = snake_gym.SnakeVecEnv(2, modules=5, episode_seconds=0.2)
    env.reset(seed=1)
    actions = sine_actions(11, 4, rows=2)
    for k in range(10):
        _, _, terminated, truncated, info = env.step(actions[k])
    # 0.2 s at 50 Hz: the tenth step reaches the time limit, which truncates.
    assert truncated.all() and not terminated.any()
    assert list(info["end"]) == ["time-limit", "time-limit"] and info["_end"].all()
    assert info["summary"][0]["steps"] == 10 and info["_summary"].all()
    seeds = env.seeds
    observation, reward, terminated, truncated, info = env.step(actions[10])
    assert info["autoreset"].all() and (reward == 0).all() and not (terminated | truncated).any()
    assert env.seeds != seeds, "each new episode has a new seed"
    reference, _, _ = snake_gym.reference_episode(env.seeds[0], actions[:0, 0], modules=5, episode_seconds=0.2)
    np.testing.assert_array_equal(observation[0], reference[0])


def test_info_carries_the_reward_terms_under_the_training_logs_names():
    env = snake_gym.SnakeVecEnv(2, modules=5)
    env.reset(seed=0)
    _, reward, _, _, info = env.step(np.full((2, 4), 0.5, np.float32))
    assert snake_gym.TERMS == [
        "torque", "velocity", "order", "undulation", "lateral", "crossings", "acceleration", "duration"
    ]
    total = sum(info[name] for name in snake_gym.TERMS)
    np.testing.assert_allclose(total, reward, rtol=1e-5, atol=1e-5)
    assert (info["clipped"] == 0).all()
    env.step(np.full((2, 4), 1.5, np.float32))
    assert (env._info()["clipped"] == 4).all(), "actions beyond [-1, 1] are clamped and counted"
