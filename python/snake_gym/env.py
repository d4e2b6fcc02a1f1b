"""``CrawlEnv``: one crawling environment, ``gymnasium.make("snake_gym/Crawl-v0")``."""

from __future__ import annotations

import json

import gymnasium
import numpy as np

from ._core import ENDS, TERMS, VecCore
from .vector import check_seed, single_spaces, task_kwargs


class CrawlEnv(gymnasium.Env):
    """One environment of the task; its arguments are ``SnakeVecEnv``'s. ``reset(seed=s)`` starts the
    episode the Rust ``SnakeEnv`` starts from ``s``; ``reset()`` goes on to the next seed.

    ``info`` holds each reward term of the step (``TERMS``), ``end`` (the termination cause or
    ``""``), ``clipped``, and at the episode's end ``summary`` (the fields of a line of ``episodes.jsonl``).
    """

    metadata = {"render_modes": []}

    def __init__(
        self,
        modules: int = 9,
        surface: str = "training",
        faults: str | None = None,
        randomise: float = 0.5,
        course: str = "straight",
        episode_seconds: float = 20.0,
        physics_ms: float | None = None,
        residual: bool = False,
    ):
        # One definition: the vector core with a single environment on the calling thread.
        kwargs = task_kwargs(
            modules=modules,
            surface=surface,
            faults=faults,
            randomise=randomise,
            course=course,
            episode_seconds=episode_seconds,
            physics_ms=physics_ms,
            residual=residual,
        )
        self._core = VecCore(1, threads=1, **kwargs)
        self.observation_space, self.action_space = single_spaces(
            self._core.observation_len, self._core.action_len
        )
        self._ended = False

    @property
    def residual_base(self) -> str | None:
        """With ``residual``, the base the actions are added to (JSON, for ``export.save_actor``)."""
        return self._core.residual_base

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        seed = check_seed(seed)
        super().reset(seed=seed)
        self._core.reset(seed)
        self._ended = False
        return self._core.observations[0].copy(), {}

    def step(self, action):
        if self._ended:
            raise RuntimeError("the episode has ended: call reset() before stepping again")
        action = np.asarray(action)
        if action.dtype not in (np.float32, np.float64):
            raise TypeError(f"action: a float32 or float64 array, got {action.dtype}")
        self._core.step(action.reshape(1, -1) if action.ndim == 1 else action)
        c = self._core
        terminated, truncated = bool(c.terminated[0]), bool(c.truncated[0])
        self._ended = terminated or truncated
        info = {name: float(c.terms[0, k]) for k, name in enumerate(TERMS)}
        info["end"] = ENDS[c.end[0]] if c.end[0] >= 0 else ""
        info["clipped"] = int(c.clipped[0])
        for _, summary in c.finished_episodes():
            info["summary"] = json.loads(summary)
        return c.observations[0].copy(), float(c.rewards[0]), terminated, truncated, info
