#!/usr/bin/env bash
# The committed DBC (protocol/snake.dbc) in the CAN world's own tools: cantools decodes the candump
# logs of three runs (read with python-can) and hand-made frames of the messages no run sends, signal
# by signal equal to `snake decode --json`, and encodes each back to its bytes; malformed frames are
# refused by both (docs/can.md).
set -euo pipefail
cd "$(dirname "$0")/.."
venv=target/dbc-venv
if [ ! -x "$venv/bin/cantools" ]; then
  if ! python3 -m venv "$venv" 2>/dev/null; then
    apt-get update -qq >/dev/null
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq python3-venv >/dev/null
    python3 -m venv "$venv"
  fi
  "$venv/bin/pip" install -q cantools==45.1.0 python-can==4.6.1
fi
cargo build --quiet --release -p snake-tools
snake=target/release/snake
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT

"$snake" run --seconds 3 --out "$out/policy" >/dev/null
"$snake" run --spec host-sim/scenarios/defective-11.toml --gait serpenoid --seconds 3 --out "$out/defective" >/dev/null
"$snake" run --ground wheels --knock-over 1 --seconds 3 --out "$out/knocked" >/dev/null
# What no run sends (stops from a module, parameters, a transfer, a configuration session's
# handshake), then two malformed frames: an
# unknown function code and a joint state 5 bytes long.
cat > "$out/hand-made.log" <<'FRAMES'
(0.000000) vcan0 000#01
(0.000100) vcan0 004#02
(0.000200) vcan0 102#0203
(0.000300) vcan0 102#0401
(0.000400) vcan0 283#0100030000C03F
(0.000500) vcan0 283#000102
(0.000600) vcan0 2C3#010000030000C03F
(0.000700) vcan0 300#000501D2040000
(0.000800) vcan0 340#00010203040506
(0.000900) vcan0 340#01FF
(0.001000) vcan0 300#010578563412
(0.001100) vcan0 300#0205
(0.001200) vcan0 380#0501D2040000
(0.001300) vcan0 240#01310A0000000000
(0.001310) vcan0 3C3#00
(0.001320) vcan0 3C3#01A1B2C3D4E5F6
(0.001330) vcan0 3C3#0205112233445566
(0.001340) vcan0 3C3#030005
(0.001350) vcan0 3C3#04
(0.001400) vcan0 401#00
(0.001500) vcan0 181#0102030405
FRAMES
args=()
for log in "$out"/policy/robot-bus.log "$out"/defective/robot-bus.log "$out"/knocked/robot-bus.log "$out/hand-made.log"; do
  "$snake" decode --json "$log" > "$log.jsonl" 2>/dev/null
  args+=("$log" "$log.jsonl")
done
"$venv/bin/python" .ci/dbc_check.py protocol/snake.dbc "${args[@]}" --malformed 2
# cantools's own command line reads the same log to the end, naming what it cannot decode.
"$venv/bin/cantools" decode --single-line protocol/snake.dbc < "$out/hand-made.log" > "$out/cantools.txt"
grep -q "Unknown frame id 1025" "$out/cantools.txt"
echo "dbc check: cantools decode read all $(wc -l < "$out/cantools.txt") hand-made frames, the unknown id named"
