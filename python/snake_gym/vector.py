"""``SnakeVecEnv``: many crawling environments stepped together in Rust threads."""

from __future__ import annotations

import json

import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ._core import ENDS, TERMS, VecCore


def single_spaces(observation_len: int, action_len: int) -> tuple[spaces.Box, spaces.Box]:
    """The observation (normalised to [-1, 1]) and action (yaw torques over their limit) spaces."""
    observation = spaces.Box(-1.0, 1.0, (observation_len,), np.float32)
    action = spaces.Box(-1.0, 1.0, (action_len,), np.float32)
    return observation, action


def check_seed(seed):
    """Gymnasium's seeds are None or a non-negative int."""
    if seed is None:
        return None
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise TypeError(f"seed: an int or None, got {type(seed).__name__}")
    if not 0 <= seed < 2**64:
        raise ValueError(f"seed={seed}: a seed is in 0..2**64")
    return int(seed)


_NUMBER = (int, float, np.integer, np.floating)
_TYPES = {
    "num_envs": ((int, np.integer), "an int"),
    "modules": ((int, np.integer), "an int"),
    "surface": ((str,), "a str"),
    "faults": ((str, type(None)), "a str or None"),
    "randomise": (_NUMBER, "a number"),
    "course": ((str,), "a str"),
    "episode_seconds": (_NUMBER, "a number"),
    "physics_ms": (_NUMBER + (type(None),), "a number or None"),
    "threads": ((int, np.integer, type(None)), "an int or None"),
    "residual": ((bool, np.bool_), "a bool"),
}


def task_kwargs(**kwargs) -> dict:
    """The task's keyword arguments, each checked for its type (the values are checked in Rust)."""
    for name, value in kwargs.items():
        types, what = _TYPES[name]
        if (isinstance(value, bool) and bool not in types) or not isinstance(value, types):
            raise TypeError(f"{name}: {what}, got {type(value).__name__}")
    return kwargs


class SnakeVecEnv(VectorEnv):
    """``num_envs`` environments of one task, stepped in Rust threads with the GIL released.

    Arguments are ``snake train``'s flags: ``modules`` (4 to 16), ``surface`` (``SURFACES``,
    ``"random"`` or ``"random:LO-HI"``: one drawn for each episode),
    ``faults`` (None, ``"thesis"``, ``"random"``, ``"random:K"`` or a robot spec TOML's path),
    ``randomise`` (probability of a randomised initial state), ``course`` (``"straight"`` or
    ``"arc:R"``), ``episode_seconds``, ``physics_ms``, ``residual`` (the actions are torques added to
    the steered serpenoid's, ``snake train --residual``; ``residual_base`` names that base for
    ``export.save_actor``). ``seed`` seeds the first reset when
    ``reset`` is given none; environment ``i`` starts from ``seed + i``.

    The arrays ``step`` returns are the core's own, overwritten by the next step (no copy per
    step); pass ``copy=True`` to get fresh ones. ``info`` holds each reward term under the names
    ``snake train`` logs (``TERMS``), ``end`` (the termination cause, ``""`` while the episode goes
    on), ``autoreset`` and ``clipped`` (action components clamped into [-1, 1]), each an array with
    its ``_name`` mask, and ``summary`` (the summaries of the episodes that ended, the fields of a line of
    ``episodes.jsonl``) when any did. (``episode`` is left to the wrappers that record episode statistics.)
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(
        self,
        num_envs: int = 16,
        modules: int = 9,
        surface: str = "training",
        faults: str | None = None,
        randomise: float = 0.5,
        course: str = "straight",
        seed: int = 0,
        episode_seconds: float = 20.0,
        physics_ms: float | None = None,
        threads: int | None = None,
        copy: bool = False,
        residual: bool = False,
    ):
        kwargs = task_kwargs(
            num_envs=num_envs,
            modules=modules,
            surface=surface,
            faults=faults,
            randomise=randomise,
            course=course,
            episode_seconds=episode_seconds,
            physics_ms=physics_ms,
            threads=threads,
            residual=residual,
        )
        self._core = VecCore(**kwargs)
        self._first_seed = check_seed(seed)
        self._copy = copy
        self.num_envs = self._core.num_envs
        self.single_observation_space, self.single_action_space = single_spaces(
            self._core.observation_len, self._core.action_len
        )
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._ends = np.array([""] + list(ENDS), dtype=object)
        self._all = np.ones(self.num_envs, dtype=bool)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        seed = check_seed(seed)
        super().reset(seed=seed)
        if seed is None and self._first_seed is not None:
            seed, self._first_seed = self._first_seed, None
        else:
            self._first_seed = None
        self._core.reset(seed)
        return self._out(self._core.observations), self._info()

    def step(self, actions):
        self._core.step(actions)
        c = self._core
        return (
            self._out(c.observations),
            self._out(c.rewards),
            self._out(c.terminated),
            self._out(c.truncated),
            self._info(),
        )

    @property
    def seeds(self) -> list[int]:
        """Each environment's current episode's seed."""
        return self._core.seeds

    @property
    def residual_base(self) -> str | None:
        """With ``residual``, the base the actions are added to (JSON, for ``export.save_actor``)."""
        return self._core.residual_base

    def _out(self, array):
        return array.copy() if self._copy else array

    def _info(self) -> dict:
        c = self._core
        info = {}
        for k, name in enumerate(TERMS):
            info[name] = c.terms[:, k].copy()
            info["_" + name] = self._all
        info["end"] = self._ends[c.end + 1]
        info["_end"] = c.end >= 0
        info["autoreset"] = c.autoreset.copy()
        info["_autoreset"] = self._all
        info["clipped"] = c.clipped.copy()
        info["_clipped"] = self._all
        finished = c.finished_episodes()
        if finished:
            episodes = np.full(self.num_envs, None, dtype=object)
            for i, summary in finished:
                episodes[i] = json.loads(summary)
            info["summary"] = episodes
            info["_summary"] = np.array([e is not None for e in episodes])
        return info
