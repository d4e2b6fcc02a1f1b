"""One plot of Stable-Baselines3's TD3 (sb3_td3.py's episodes.csv) against `snake train`
(episodes.jsonl): episode reward against transitions and against wall-clock time.

    python python/examples/plot_crosscheck.py --sb3 target/xcheck/sb3 \
        --snake target/xcheck/snake-600k --snake-seconds 317 --out docs/img/python-sb3-crosscheck.svg

`snake train`'s log has no clock (a resumed run must reproduce it byte for byte), so its episodes are
placed in wall-clock time at the run's mean rate: `--snake-seconds`, the run's time, over its
transitions.
"""

import argparse
import csv
import json
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def moving_average(values, n=20):
    values = np.asarray(values, dtype=float)
    sums = np.cumsum(values)
    out = np.empty_like(values)
    for i in range(len(values)):
        lo = max(0, i - n + 1)
        out[i] = (sums[i] - (sums[lo - 1] if lo else 0.0)) / (i - lo + 1)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sb3", type=pathlib.Path, required=True)
    parser.add_argument("--snake", type=pathlib.Path, required=True)
    parser.add_argument("--snake-seconds", type=float, required=True)
    parser.add_argument("--out", type=pathlib.Path, required=True)
    args = parser.parse_args()
    with (args.sb3 / "episodes.csv").open() as f:
        sb3 = list(csv.DictReader(f))
    sb3_t = [float(r["seconds"]) for r in sb3]
    sb3_n = [int(r["transitions"]) for r in sb3]
    sb3_r = [float(r["reward"]) for r in sb3]
    snake = [json.loads(line) for line in (args.snake / "episodes.jsonl").open()]
    snake_n = [r["total_steps"] for r in snake]
    snake_r = [r["reward"] for r in snake]
    rate = snake_n[-1] / args.snake_seconds
    snake_t = [n / rate for n in snake_n]
    fig, (by_steps, by_time) = plt.subplots(1, 2, figsize=(11, 4))
    for ax, sb3_x, snake_x, label in [
        (by_steps, sb3_n, snake_n, "transitions"),
        (by_time, sb3_t, snake_t, "wall-clock s (2-core machine)"),
    ]:
        ax.plot(sb3_x, sb3_r, color="tab:blue", alpha=0.15, lw=0.6)
        ax.plot(snake_x, snake_r, color="tab:orange", alpha=0.15, lw=0.6)
        ax.plot(sb3_x, moving_average(sb3_r), color="tab:blue", lw=1.8, label="SB3 TD3 (Crawl-v0, 1 env, 1 update/transition)")
        ax.plot(snake_x, moving_average(snake_r), color="tab:orange", lw=1.8, label="snake train (fast preset, 16 envs)")
        ax.set_xlabel(label)
        ax.grid(alpha=0.3)
    by_steps.set_xlim(0, max(sb3_n) * 1.05)
    by_steps.set_ylabel("episode reward (20-episode mean bold)")
    by_steps.set_ylim(min(min(sb3_r), min(snake_r[: len(snake_r) // 4])) * 1.1, max(sb3_r) * 1.3)
    by_time.legend(loc="upper left", fontsize=8)
    fig.suptitle("TD3, 9 modules, randomised starts p = 0.5: Stable-Baselines3 against snake train")
    fig.tight_layout()
    fig.savefig(args.out)
    print(f"wrote {args.out}: SB3 {sb3_n[-1]} transitions in {sb3_t[-1]:.0f} s, snake train {snake_n[-1]} in {args.snake_seconds:.0f} s")


if __name__ == "__main__":
    main()
