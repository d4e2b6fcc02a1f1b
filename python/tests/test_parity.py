"""Episodes driven from Python equal the Rust environment's bit for bit."""

import gymnasium
import numpy as np
import pytest

import snake_gym


@pytest.mark.parametrize(
    "kwargs",
    [
        {"randomise": 1.0},
        {"modules": 11, "faults": "thesis", "surface": "unseen-3"},
        {"modules": 7, "faults": "random", "surface": "random:0.5-2"},
        {"modules": 9, "faults": "random", "residual": True},
    ],
)
def test_the_single_environment_is_the_rust_environment(sine_actions, kwargs):
    env = gymnasium.make("snake_gym/Crawl-v0", **kwargs).unwrapped
    steps = 60
    actions = sine_actions(steps, env.action_space.shape[0])[:, 0]
    observations, rewards, end = snake_gym.reference_episode(5, actions, **kwargs)
    observation, _ = env.reset(seed=5)
    np.testing.assert_array_equal(observation, observations[0])
    for k in range(len(rewards)):
        observation, reward, terminated, truncated, info = env.step(actions[k])
        np.testing.assert_array_equal(observation, observations[k + 1])
        assert reward == rewards[k]
    assert (info["end"] or None) == end


def test_the_vector_environment_is_gymnasiums_sync_vector_of_the_single_one(sine_actions):
    """Through autoresets too: Gymnasium's own vector of `Crawl-v0`s, stepped in Python, and the Rust
    vector environment on two threads give the same arrays."""
    kwargs = {"modules": 5, "episode_seconds": 0.3, "randomise": 1.0}
    ours = snake_gym.SnakeVecEnv(4, threads=2, **kwargs)
    theirs = gymnasium.vector.SyncVectorEnv(
        [lambda: gymnasium.make("snake_gym/Crawl-v0", **kwargs) for _ in range(4)],
        autoreset_mode=gymnasium.vector.AutoresetMode.NEXT_STEP,
    )
    a, _ = ours.reset(seed=11)
    b, _ = theirs.reset(seed=11)
    np.testing.assert_array_equal(a, b)
    actions = sine_actions(40, 4, rows=4)
    autoresets = 0
    for k in range(40):
        x = ours.step(actions[k])
        y = theirs.step(actions[k])
        for mine, gyms in zip(x[:4], y[:4]):
            np.testing.assert_array_equal(mine, gyms)
        autoresets += x[4]["autoreset"].sum()
    # 0.3 s episodes are 15 steps: every environment began a second episode at least.
    assert autoresets >= 4


def test_each_vector_environment_is_the_rust_environment_from_its_seed(sine_actions):
    env = snake_gym.SnakeVecEnv(3, modules=7, randomise=1.0)
    first, _ = env.reset(seed=20)
    actions = sine_actions(25, 6, rows=3)
    seen = [first.copy()]
    for k in range(25):
        seen.append(env.step(actions[k])[0].copy())
    for i in range(3):
        reference, _, _ = snake_gym.reference_episode(20 + i, np.ascontiguousarray(actions[:, i]), modules=7, randomise=1.0)
        np.testing.assert_array_equal(np.array([s[i] for s in seen]), reference)
