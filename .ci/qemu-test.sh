#!/usr/bin/env bash
# The policy on a Cortex-M4 under QEMU: builds firmware/ports/qemu, runs it on mps2-an386, checks that
# its output bits for every golden vector are the x86 build's, and prints its instruction counts.
set -euo pipefail
cd "$(dirname "$0")/.."

if ! command -v qemu-system-arm >/dev/null; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq qemu-system-arm >/dev/null
fi

# The x86 side: the host builds reproduce firmware/policy/golden/expected.txt and
# firmware/joint/golden/tick.txt (the test step's build: release and the whole workspace, whose features
# a `-p` selection would change, and build much of it again).
cargo test --release --quiet --workspace --tests -- goldens:: the_tick_gives_the_golden_bits

out=$(mktemp)
trap 'rm -f "$out"' EXIT
# The image exits through semihosting: 0 when every call succeeded, 1 on any panic.
(cd firmware/ports/qemu && timeout 300 cargo run --release --quiet) >"$out"

if ! grep '^golden ' "$out" | diff -u firmware/policy/golden/expected.txt -; then
  echo "FAIL: the Cortex-M4 output bits differ from the x86 build's (diff above)" >&2
  exit 1
fi
echo "bit-exact: $(grep -c '^golden ' "$out") golden inferences identical on x86 and Cortex-M4"
if ! grep '^joint ' "$out" | diff -u firmware/joint/golden/tick.txt -; then
  echo "FAIL: the Cortex-M4 joint torques differ from the x86 build's (diff above)" >&2
  exit 1
fi
echo "bit-exact: $(grep -c '^joint ' "$out") joint control ticks identical on x86 and Cortex-M4"
grep -E '^(clock|calls|load|cost|memory|verify) ' "$out"

# The joint control tick's budget on the Cortex-M4 (issue 14): at most 400 instructions on average.
mean=$(sed -n 's/^cost joint tick instructions mean=\([0-9]*\) .*/\1/p' "$out")
if [ -z "$mean" ] || [ "$mean" -gt 400 ]; then
  echo "FAIL: the joint tick takes ${mean:-an unknown number of} instructions on average; the bound is 400" >&2
  exit 1
fi
echo "joint tick: $mean instructions on average, within the bound of 400"
grep -q '^verify n=11 ' "$out" || { echo "FAIL: no signature check ran on the Cortex-M4" >&2; exit 1; }
