"""A policy from Python goes to the firmware: the actor's layers written by `snake_gym.export`, then
`snake quantize` and `snake run --policy`, the way a user of SB3 or RLlib takes theirs."""

import json
import os
import pathlib
import re
import subprocess

import numpy as np
import pytest
from safetensors.numpy import load_file

import snake_gym

from snake_gym.export import save_actor

REPO = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture
def snake():
    """The `snake` CLI: $SNAKE_BIN, or the workspace's release build. CI builds it before this runs;
    elsewhere a missing build skips the test rather than building the workspace."""
    path = pathlib.Path(os.environ.get("SNAKE_BIN", REPO / "target/release/snake"))
    if not path.exists():
        if os.environ.get("CI"):
            pytest.fail(f"{path} is missing: CI builds it before the Python tests")
        pytest.skip(f"{path} is not built (cargo build --release -p snake-tools)")
    return str(path)


def zeros(outputs, inputs):
    return np.zeros((outputs, inputs), np.float32), np.zeros(outputs, np.float32)


def through_the_firmware(snake, layers, tmp_path, residual_base=None):
    """Saves `layers`, quantizes them and runs the blob for 5 s with `snake run`: its output and the
    mean speed it prints."""
    weights, blob = tmp_path / "actor.safetensors", tmp_path / "policy.blob"
    save_actor(layers, str(weights), residual_base=residual_base)
    quantized = subprocess.run(
        [snake, "quantize", "--weights", str(weights), "--modules", "9", "--rollouts", "2", "--out", str(blob)],
        capture_output=True, text=True,
    )
    assert quantized.returncode == 0, quantized.stderr
    run = subprocess.run(
        [snake, "run", "--policy", str(blob), "--seconds", "5", "--out", str(tmp_path / "run")],
        capture_output=True, text=True,
    )
    assert run.returncode == 0, run.stderr
    return run.stdout, float(re.search(r"mean speed\s+([0-9.]+) m/s", run.stdout).group(1))


def test_save_actor_refuses_layers_that_do_not_chain(tmp_path):
    with pytest.raises(ValueError, match="3 layers"):
        save_actor([zeros(64, 51), zeros(8, 64)], str(tmp_path / "a"))
    with pytest.raises(ValueError, match="l2: takes 32 inputs, l1 gives 64"):
        save_actor([zeros(64, 51), zeros(64, 32), zeros(8, 64)], str(tmp_path / "a"))
    bad = zeros(8, 64)
    bad[0][0, 0] = np.nan
    with pytest.raises(ValueError, match="finite"):
        save_actor([zeros(64, 51), zeros(64, 64), bad], str(tmp_path / "a"))


def test_an_actor_written_from_python_crawls_through_the_firmware(tmp_path, snake):
    # The shipped 9-module actor's layers, as a Python trainer would hold them (numpy arrays).
    shipped = load_file(str(REPO / "experiments/fast-n9-s1/policy.safetensors"))
    layers = [(shipped[f"l{k}.weight"], shipped[f"l{k}.bias"]) for k in (1, 2, 3)]
    out, speed = through_the_firmware(snake, layers, tmp_path)
    assert speed >= 0.3, out


def test_save_actor_refuses_a_residual_base_it_cannot_read(tmp_path):
    for bad in ["{amplitude", "[30, 40, 1]"]:
        with pytest.raises(ValueError, match="residual_base"):
            save_actor([zeros(64, 51), zeros(64, 64), zeros(8, 64)], str(tmp_path / "a"), residual_base=bad)


def test_a_residual_actor_written_from_python_runs_over_its_base(tmp_path, snake):
    # The zero actor over the environment's base: what the firmware runs is the base alone, from the
    # blob the quantizer makes of the file (the base goes in with the layers).
    env = snake_gym.SnakeVecEnv(num_envs=1, residual=True)
    assert json.loads(env.residual_base) == {"amplitude_deg": 30.0, "kp": 40.0, "kd": 1.0}
    obs, act = env.single_observation_space.shape[0], env.single_action_space.shape[0]
    layers = [zeros(64, obs), zeros(64, 64), zeros(act, 64)]
    out, speed = through_the_firmware(snake, layers, tmp_path, residual_base=env.residual_base)
    assert "residual policy" in out, out
    assert speed >= 0.2, out
