#!/usr/bin/env bash
# The firmware in the loop on real SocketCAN, inside a VM (this kernel has no CAN): every joint node and
# the brain a separate process on vcan0/vcan1, candump capturing the robot bus, an emergency stop sent with
# cansend obeyed.
set -euo pipefail
cd "$(dirname "$0")/.."

# The workspace's builds, which the steps before made: a `-p snake-sil` selection resolves other
# features and would compile much of the simulator again. VCAN_TEST_BIN names the test binary where the
# caller built it already (.ci/run: its `cargo test` runs meanwhile and holds cargo's lock).
test_bin=${VCAN_TEST_BIN:-}
if [[ -z $test_bin ]]; then
  cargo build --quiet --release --workspace --bins
  test_bin=$(cargo test --release --workspace --no-run 2>&1 | grep -o 'target/release/deps/vcan-[0-9a-f]*' | head -n 1)
fi
[[ -x $test_bin ]] || { echo "vcan test binary not found" >&2; exit 1; }

run_in_vm() {
  # The tests take about 660 s under TCG on a core of their own, more beside CI's other steps (.ci/run runs
  # them in the background); the VM's default 600 s would not do.
  VM_TEST_TIMEOUT=${VM_TEST_TIMEOUT:-1800} bash .ci/vm-test.sh -- sh -c "
  candump -L vcan0 > /tmp/robot-bus.log & dump=\$!
  $test_bin --ignored --test-threads 1 --nocapture; status=\$?
  kill \$dump
  frames=\$(wc -l < /tmp/robot-bus.log)
  echo \"candump captured \$frames robot-bus frames\"
  [ \"\$frames\" -gt 10000 ] || { echo 'candump captured too little' >&2; exit 1; }
  exit \$status
"
}
run_in_vm
