"""Stable-Baselines3's gradient steps per second on the sizes of `cargo bench -p snake-rl`.

Not run by CI. Needs `pip install stable-baselines3` (pulls torch). One thread, like the Rust side:
    python tools/rl/bench/sb3_td3.py            # TD3
    python tools/rl/bench/sb3_td3.py --sac      # SAC
Observation 51, action 8, batch 256, hidden 64x64 and 256x256; median of 3 timings of `train()`.
"""

import sys
import time

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import SAC, TD3
from stable_baselines3.common.logger import configure

OBS, ACT, BATCH, FILL, STEPS, REPEATS = 51, 8, 256, 10_000, 300, 3


class Dummy(gym.Env):
    observation_space = gym.spaces.Box(-1.0, 1.0, (OBS,), np.float32)
    action_space = gym.spaces.Box(-1.0, 1.0, (ACT,), np.float32)

    def reset(self, seed=None, options=None):
        return np.zeros(OBS, np.float32), {}

    def step(self, action):
        return np.zeros(OBS, np.float32), 0.0, False, False, {}


def updates_per_second(algo, hidden):
    model = algo("MlpPolicy", Dummy(), batch_size=BATCH, policy_kwargs={"net_arch": hidden}, device="cpu", seed=0)
    model.set_logger(configure(None, []))
    rng = np.random.default_rng(0)
    for _ in range(FILL):
        obs = rng.uniform(-1, 1, (1, OBS)).astype(np.float32)
        act = rng.uniform(-1, 1, (1, ACT)).astype(np.float32)
        model.replay_buffer.add(obs, obs, act, rng.normal(size=1), np.zeros(1), [{}])
    model.train(gradient_steps=20, batch_size=BATCH)
    rates = []
    for _ in range(REPEATS):
        start = time.perf_counter()
        model.train(gradient_steps=STEPS, batch_size=BATCH)
        rates.append(STEPS / (time.perf_counter() - start))
    return sorted(rates)[REPEATS // 2]


if __name__ == "__main__":
    torch.set_num_threads(1)
    algo = SAC if "--sac" in sys.argv else TD3
    for hidden in ([64, 64], [256, 256]):
        print(f"sb3 {algo.__name__.lower()} {hidden[0]}x{hidden[1]}: {updates_per_second(algo, hidden):.0f} updates/s")
