"""What a user can get wrong raises ValueError or TypeError with the Rust message: never a panic."""

import gymnasium
import numpy as np
import pytest

import snake_gym


@pytest.mark.parametrize(
    "kwargs, error, message",
    [
        ({"surface": "ice"}, ValueError, 'surface "ice": one of training, unseen-1, unseen-2, unseen-3'),
        ({"modules": 3}, ValueError, "3 modules"),
        ({"modules": 300}, ValueError, "modules=300"),
        ({"modules": -1}, ValueError, "modules=-1"),
        ({"modules": "nine"}, TypeError, "modules"),
        ({"modules": 6, "faults": "thesis"}, ValueError, "module"),
        ({"faults": "random:many"}, ValueError, "random:many"),
        ({"faults": "no/such/spec.toml"}, ValueError, "no/such/spec.toml"),
        ({"course": "zigzag"}, ValueError, "zigzag"),
        ({"randomise": 2.0}, ValueError, "probability"),
        ({"num_envs": 0}, ValueError, "num_envs=0"),
        ({"seed": -3}, ValueError, "seed=-3"),
        ({"residual": 1}, TypeError, "residual: a bool"),
    ],
)
def test_bad_arguments_are_refused_with_the_reason(kwargs, error, message):
    with pytest.raises(error, match=None) as refused:
        snake_gym.SnakeVecEnv(**{"num_envs": 2, **kwargs})
    assert message in str(refused.value)


def test_bad_arguments_to_make_are_refused_too():
    with pytest.raises(ValueError, match="unseen-9"):
        gymnasium.make("snake_gym/Crawl-v0", surface="unseen-9")


@pytest.fixture
def env():
    env = snake_gym.SnakeVecEnv(2, modules=5)
    env.reset(seed=0)
    return env


@pytest.mark.parametrize(
    "actions, error, message",
    [
        (np.zeros((2, 3), np.float32), ValueError, "shape [2, 3]: expected (2, 4)"),
        (np.zeros((8,), np.float32), TypeError, "1 dimensions"),
        (np.zeros((2, 4), np.int64), TypeError, "int64"),
        ([[0.0] * 4] * 2, TypeError, "list"),
        (np.array([[0, 0, np.nan, 0], [0] * 4], np.float32), ValueError, "action 2 of environment 0 is NaN"),
        (np.array([[0] * 4, [0, np.inf, 0, 0]], np.float64), ValueError, "environment 1 is inf"),
    ],
)
def test_bad_actions_are_refused_before_any_environment_steps(env, actions, error, message):
    before = env._core.observations.copy()
    with pytest.raises(error) as refused:
        env.step(actions)
    assert message in str(refused.value)
    np.testing.assert_array_equal(env._core.observations, before)


def test_the_single_environment_refuses_bad_actions_and_steps_past_the_end():
    env = gymnasium.make("snake_gym/Crawl-v0", modules=5, episode_seconds=0.04).unwrapped
    env.reset(seed=0)
    with pytest.raises(TypeError, match="int64"):
        env.step(np.zeros(4, np.int64))
    with pytest.raises(ValueError, match="NaN"):
        env.step(np.array([np.nan, 0, 0, 0], np.float32))
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(5, np.float32))
    env.step(np.zeros(4, np.float32))
    _, _, _, truncated, _ = env.step(np.zeros(4, np.float32))
    assert truncated
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(4, np.float32))
