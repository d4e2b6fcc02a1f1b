#!/usr/bin/env bash
# What CI leaves out for torch's size: the wheel installed as a user installs it (`pip install
# ./python`), then a few thousand steps of Stable-Baselines3's TD3 and a few iterations of RLlib's SAC
# with 2 env runners, each actor exported, quantized and run through the firmware. In a virtual
# environment of its own (target/python-ml-venv); about 3 minutes once torch and Ray are installed
# (their first install downloads about 3 GB).
set -euo pipefail
cd "$(dirname "$0")/../.."
SECONDS=0

venv=target/python-ml-venv
[[ -x $venv/bin/python ]] || python3 -m venv "$venv"
"$venv/bin/pip" install -q --disable-pip-version-check "./python[sb3,rllib,test]"
cargo build --quiet --release -p snake-tools
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT

check() {  # ACTOR NAME: quantize the exported actor and crawl with it for 2 s through the firmware
  target/release/snake quantize --weights "$1" --modules 9 --rollouts 1 --max-error 1 --out "$out/$2.blob" >/dev/null
  target/release/snake run --policy "$out/$2.blob" --seconds 2 --out "$out/$2-run" | grep -E "distance|mean speed"
}

"$venv/bin/python" python/examples/sb3_td3.py --steps 3000 --out "$out/sb3"
check "$out/sb3/actor.safetensors" sb3
"$venv/bin/python" python/examples/rllib_sac.py --runners 2 --envs-per-runner 4 --iterations 3 --out "$out/rllib"
check "$out/rllib/actor.safetensors" rllib
echo "smoke: SB3 and RLlib trained, exported and ran through the firmware in $SECONDS s"
