#!/usr/bin/env bash
# A recording read back by the Rerun Python SDK at the crate's version (docs/record.md): the thesis's
# defective 11-module robot under the serpenoid, its faults against the robot bus's fault frames.
set -euo pipefail
cd "$(dirname "$0")/.."
version=$(grep -A1 '^name = "rerun"$' Cargo.lock | sed -n 's/^version = "\(.*\)"/\1/p')
venv=target/rerun-venv
if [ ! -x "$venv/bin/rerun" ] || ! "$venv/bin/python" -c "import rerun, sys; sys.exit(rerun.__version__ != '$version')"; then
  if ! python3 -m venv "$venv" 2>/dev/null; then
    apt-get update -qq >/dev/null
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq python3-venv >/dev/null
    python3 -m venv "$venv"
  fi
  "$venv/bin/pip" install -q "rerun-sdk==$version"
fi
cargo build --quiet --release -p snake-tools
snake=target/release/snake
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
seconds=3
"$snake" run --spec host-sim/scenarios/defective-11.toml --gait serpenoid --seconds $seconds \
  --out "$out/run" --rerun "$out/run.rrd" --animate >/dev/null
"$snake" decode "$out/run/robot-bus.log" --function 1 > "$out/faults.txt"
"$venv/bin/python" .ci/rerun_check.py "$out/run.rrd" "$out/faults.txt" 11 $seconds
"$venv/bin/rerun" rrd stats "$out/run.rrd" 2>/dev/null | head -5 || true
ls -l "$out/run/top.gif" "$out/run/side.gif" | awk '{print $5, $9}'
