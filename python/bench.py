"""Throughput of the vector environment through Python against the same VecEnv stepped from Rust.

    python python/bench.py [--envs 16] [--steps 200] [--repeats 3]

Both step `--envs` 9-module environments with the same actions, `sin(2π 0.8 t + joint)`, for
`--steps` steps; each figure is the median of `--repeats` runs, taken in alternation so that the
machine's load falls on both alike.
"""

import argparse
import statistics
import time

import numpy as np

import snake_gym


def python_throughput(num_envs: int, steps: int) -> float:
    env = snake_gym.SnakeVecEnv(num_envs)
    env.reset(seed=0)
    act_len = env.single_action_space.shape[0]
    joint = np.arange(act_len, dtype=np.float32)
    start = time.perf_counter()
    for k in range(steps):
        actions = np.sin(2 * np.pi * 0.8 * (k * 0.02) + joint, dtype=np.float32)
        env.step(np.broadcast_to(actions, (num_envs, act_len)).copy())
    return num_envs * steps / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", type=int, default=16)
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    ours, rust = [], []
    for _ in range(args.repeats):
        rust.append(snake_gym.rust_throughput(args.envs, args.steps))
        ours.append(python_throughput(args.envs, args.steps))
    r, p = statistics.median(rust), statistics.median(ours)
    print(f"{args.envs} environments of 9 modules, {args.steps} steps, median of {args.repeats}:")
    print(f"  Rust VecEnv        {r:8.0f} transitions/s")
    print(f"  through Python     {p:8.0f} transitions/s")
    print(f"  ratio              {p / r:8.1%}")


if __name__ == "__main__":
    main()
