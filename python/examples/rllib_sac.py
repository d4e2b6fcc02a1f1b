"""SAC from Ray RLlib on the vector environment, scaled out over env runners.

    python python/examples/rllib_sac.py --runners 2 --envs-per-runner 8 --iterations 20

Each env runner steps one `SnakeVecEnv` of `--envs-per-runner` environments (Rust threads, the
GIL released); `--runners` of them run as Ray actors, on this machine or, with `--address auto`
after `ray start --head` here and `ray start --address HEAD:6379` on the workers, across a cluster.
Prints, per iteration, the transitions sampled and their rate, and writes the actor's mean head in
the layout `snake quantize --weights` reads.
"""

import argparse
import pathlib
import time

import ray
from ray import tune
from ray.rllib.algorithms.sac import SACConfig
from ray.rllib.core.rl_module.default_model_config import DefaultModelConfig

import snake_gym
from snake_gym.export import from_torch, save_actor


def make_env(ctx):
    """RLlib's env creator: with `num_envs` (vector_entry_point mode) the Rust vector environment."""
    kwargs = {k: v for k, v in dict(ctx).items() if k != "num_envs"}
    if "num_envs" in ctx:
        # RLlib keeps the arrays a step returns in its episodes: they must not be overwritten.
        return snake_gym.SnakeVecEnv(ctx["num_envs"], copy=True, **kwargs)
    return snake_gym.CrawlEnv(**kwargs)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runners", type=int, default=2)
    parser.add_argument("--envs-per-runner", type=int, default=8)
    parser.add_argument("--iterations", type=int, default=20)
    parser.add_argument("--modules", type=int, default=9)
    parser.add_argument("--address", default=None, help="a Ray cluster's address (`auto` to join one)")
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("target/rllib-sac"))
    args = parser.parse_args()
    ray.init(address=args.address, include_dashboard=False, log_to_driver=False)
    tune.register_env("snake-crawl", make_env)
    config = (
        SACConfig()
        .environment("snake-crawl", env_config={"modules": args.modules})
        .env_runners(
            num_env_runners=args.runners,
            num_envs_per_env_runner=args.envs_per_runner,
            gym_env_vectorize_mode="vector_entry_point",
            rollout_fragment_length=50,
        )
        .training(train_batch_size_per_learner=256, num_steps_sampled_before_learning_starts=1000)
        .rl_module(model_config=DefaultModelConfig(fcnet_hiddens=[64, 64], fcnet_activation="relu"))
    )
    algo = config.build_algo()
    start, sampled = time.perf_counter(), 0
    for i in range(args.iterations):
        result = algo.train()
        sampled = result["env_runners"]["num_env_steps_sampled_lifetime"]
        reward = result["env_runners"].get("episode_return_mean", float("nan"))
        print(f"iteration {i + 1}: {sampled} transitions, {sampled / (time.perf_counter() - start):.0f}/s, "
              f"episode return {reward:.1f}")
    module = algo.get_module()
    args.out.mkdir(parents=True, exist_ok=True)
    layers = from_torch(module.pi_encoder, None) + from_torch(module.pi, args.modules - 1)
    save_actor(layers, str(args.out / "actor.safetensors"))
    print(f"{args.runners} runners x {args.envs_per_runner} environments: "
          f"{sampled / (time.perf_counter() - start):.0f} transitions/s; wrote {args.out}/actor.safetensors")
    algo.stop()
    ray.shutdown()


if __name__ == "__main__":
    main()
