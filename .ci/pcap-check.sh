#!/usr/bin/env bash
# A run's pcap decodes in tshark as CAN frames with the ids of its candump log.
set -euo pipefail
cd "$(dirname "$0")/.."
if ! command -v tshark >/dev/null; then
  apt-get update -qq >/dev/null
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq tshark >/dev/null
fi
out=$(mktemp -d)
cargo run --quiet --release -p snake-tools -- run --modules 5 --seconds 1 --out "$out" >/dev/null
tshark -r "$out/robot-bus.pcap" -T fields -e can.id 2>/dev/null | awk '{ printf "%03X\n", $1 }' > "$out/tshark.ids"
sed -E 's/^\([0-9.]+\) vcan0 ([0-9A-F]{3})#.*/\1/' "$out/robot-bus.log" > "$out/candump.ids"
frames=$(wc -l < "$out/candump.ids")
if [ "$frames" -lt 100 ] || ! cmp -s "$out/tshark.ids" "$out/candump.ids"; then
  echo "pcap check failed: tshark and candump disagree ($frames frames)"; diff "$out/tshark.ids" "$out/candump.ids" | head
  exit 1
fi
echo "pcap check: tshark decodes all $frames CAN frames with the candump log's ids"
