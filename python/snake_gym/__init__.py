"""The modular snake robot's crawling task (thesis sections 4.5-4.7) for Python.

The simulator is host-sim (rapier3d); the observation, action, reward and termination are the ones
``snake train`` trains on, from the same Rust crate (``snake-env``).

- ``SnakeVecEnv(num_envs, ...)``: a ``gymnasium.vector.VectorEnv`` whose environments step in Rust
  threads, with next-step autoreset.
- ``gymnasium.make("snake_gym/Crawl-v0", ...)``: one environment (``CrawlEnv``), registered on import;
  ``gymnasium.make_vec("snake_gym/Crawl-v0", num_envs, vectorization_mode="vector_entry_point")`` gives
  ``SnakeVecEnv``.
- ``snake_gym.export``: a trained actor's weights in the safetensors layout ``snake quantize`` reads.
"""

import gymnasium

from ._core import ENDS, SURFACES, TERMS, reference_episode, rust_throughput
from .env import CrawlEnv
from .vector import SnakeVecEnv

__all__ = [
    "CrawlEnv",
    "ENDS",
    "SURFACES",
    "SnakeVecEnv",
    "TERMS",
    "reference_episode",
    "rust_throughput",
]

gymnasium.register(
    id="snake_gym/Crawl-v0",
    entry_point="snake_gym.env:CrawlEnv",
    vector_entry_point="snake_gym.vector:SnakeVecEnv",
    # The time limit is the task's own (`episode_seconds`): its end is `truncated`, as in `snake train`.
    disable_env_checker=False,
)
