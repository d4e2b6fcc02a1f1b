"""TD3 from Stable-Baselines3 on the crawling task, the reference our own trainer is checked against.

    python python/examples/sb3_td3.py --steps 100000 --out target/sb3-td3

Trains on `snake_gym/Crawl-v0` (9 modules, randomised starts with probability 0.5: `snake train`'s
task), with `snake train`'s actor size (two hidden layers of 64, ReLU, tanh), and writes:
- `episodes.csv`: one line per episode, wall-clock seconds, transitions, the episode's reward;
- `actor.safetensors`: the actor in the layout `snake quantize --weights` reads, so that
  `snake quantize --weights OUT/actor.safetensors --modules 9 --rollouts 4 --out OUT/policy.blob` and
  `snake run --policy OUT/policy.blob` take it to the firmware.
"""

from __future__ import annotations

import argparse
import csv
import pathlib
import time

import gymnasium
from stable_baselines3 import TD3
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.noise import NormalActionNoise

import snake_gym  # noqa: F401  (registers snake_gym/Crawl-v0)
from snake_gym.export import from_sb3, save_actor


class EpisodeLog(BaseCallback):
    """Writes each finished episode's reward with the wall-clock time and transitions so far."""

    def __init__(self, path: pathlib.Path, minutes: float | None):
        super().__init__()
        self.deadline = None if minutes is None else time.perf_counter() + 60 * minutes
        self.file = path.open("w", newline="")
        self.out = csv.writer(self.file)
        self.out.writerow(["seconds", "transitions", "reward", "steps", "end"])
        self.start = time.perf_counter()
        self.rewards = 0.0

    def _on_step(self) -> bool:
        self.rewards += float(self.locals["rewards"][0])
        info = self.locals["infos"][0]
        if self.locals["dones"][0]:
            episode = info.get("summary", {})
            self.out.writerow([
                f"{time.perf_counter() - self.start:.2f}", self.num_timesteps, f"{self.rewards:.1f}",
                episode.get("steps", ""), info.get("end", ""),
            ])
            self.file.flush()
            self.rewards = 0.0
        return self.deadline is None or time.perf_counter() < self.deadline


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=100_000)
    parser.add_argument("--modules", type=int, default=9)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--minutes", type=float, default=None, help="stop after this wall-clock time")
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("target/sb3-td3"))
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    env = gymnasium.make("snake_gym/Crawl-v0", modules=args.modules)
    actions = env.action_space.shape[0]
    model = TD3(
        "MlpPolicy",
        env,
        policy_kwargs={"net_arch": [64, 64]},
        action_noise=NormalActionNoise(mean=[0.0] * actions, sigma=[0.1] * actions),
        learning_starts=min(10_000, args.steps // 2),
        seed=args.seed,
        verbose=0,
    )
    log = EpisodeLog(args.out / "episodes.csv", args.minutes)
    model.learn(total_timesteps=args.steps, callback=log, progress_bar=False)
    save_actor(from_sb3(model), str(args.out / "actor.safetensors"))
    print(f"trained {model.num_timesteps} transitions in {time.perf_counter() - log.start:.0f} s; wrote {args.out}/episodes.csv, "
          f"{args.out}/actor.safetensors")


if __name__ == "__main__":
    main()
