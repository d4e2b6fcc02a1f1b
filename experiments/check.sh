#!/usr/bin/env bash
# The shipped policies against issue 15's bars (docs/EXPERIMENTS.md, experiment 6), on the first
# EPISODES of the tables' 20 (CI): `snake eval` of the float and the quantized form of each, from
# randomised starts (probability 1), failing under the bar (less one episode: a bar is a 20-episode
# figure). `bash experiments/check.sh [EPISODES]` (default 5).
set -euo pipefail
cd "$(dirname "$0")/.."
episodes=${1:-5}
cargo build --release -q -p snake-tools
snake=target/release/snake
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT

check() { # NAME MIN_SUCCESS MIN_SPEED TASK... (over $EPISODES episodes if set, else the script's;
  # the forms in $FORMS if set, else both)
  local name=$1 speed=$3 episodes=${EPISODES:-$episodes}
  # The bars are over the tables' 20 episodes; on fewer, one failed episode is allowed beyond them.
  local success
  success=$(awk -v bar="$2" -v k="$episodes" 'BEGIN { s = bar - 1 / k; print (s > 0 ? s : 0) }')
  shift 3
  for form in ${FORMS:-safetensors blob}; do
    "$snake" eval --policy "experiments/$name/policy.$form" --out "$out/$count-$form" --episodes "$episodes" \
      --randomise 1 --min-success "$success" --min-speed "$speed" "$@" | tail -2 | head -1 |
      sed "s|^|$name $form $*: |"
  done
}

# The checks run side by side, one per core; their reports print in order at the end.
jobs=$(nproc)
pending=0
count=0
failed=0
queue() { # as check
  count=$((count + 1))
  check "$@" >"$out/check-$count.log" 2>&1 &
  pending=$((pending + 1))
  if [ "$pending" -ge "$jobs" ]; then
    wait -n || failed=1
    pending=$((pending - 1))
  fi
}

# Issue 15: 5, 7 and 9 modules, at least 90 % success at 0.3 m/s or more.
for name in fast-n5-s1 fast-n7-s1 fast-n9-s1 fast-n5-s2 fast-n7-s2 fast-n9-s2 fast-n5-s3 fast-n7-s3 fast-n9-s3; do
  n=${name#fast-n}; n=${n%-s*}
  queue "$name" 0.9 0.3 --modules "$n"
done

# The defective 11-module robot: at least 80 % at 0.15 m/s or more.
for name in fast-n11-defective-s1 fast-n11-defective-s2 fast-n11-defective-s3; do
  queue "$name" 0.8 0.15 --modules 11 --faults thesis
done

# The 7-module policies on the unseen surfaces: at least 80 % success. Not seed 3, to keep CI under
# 30 minutes (its table rows come from `bash experiments/run.sh 6`).
for name in fast-n7-s1 fast-n7-s2; do
  for surface in unseen-1 unseen-2 unseen-3; do
    queue "$name" 0.8 0 --modules 7 --surface "$surface"
  done
done

# Issue 19: the modular actor on lengths it never saw in training: at least 80 % success at 0.2 m/s
# or more, over the table's 20 episodes (its failures are a few randomised starts it never gets
# going from, which 5 episodes cannot weigh). The blob, which the brain runs; its float form gives
# the same figures to within 0.01 m/s (docs/reconfiguration.md). Of the unseen lengths, one between
# the trained ones and the two past the longest, where it does worst (6 and 10 pass with 90-100 %).
for n in 8 12 13; do
  FORMS=blob EPISODES=20 queue modular-s3 0.8 0.2 --modules "$n"
done
# The same actor trained with lost nodes in the mix, on 8 modules with 0 or 1 lost node per episode
# (passive links it never met on that length).
FORMS=blob EPISODES=20 queue modular-lost-s3 0.8 0.2 --modules 8 --faults lost:1

# Issue 15, point 5: the residual actor on experiment 7's 20 unseen fault draws (0 to 3 joints stuck
# or unpowered), at least 70 % success at 0.15 m/s or more. One seed's blob, to keep CI under 30
# minutes (the three seeds' rows come from `bash experiments/run.sh 14`).
FORMS=blob EPISODES=20 queue modular-residual-s2 0.7 0.15 --modules 9 --faults random

while [ "$pending" -gt 0 ]; do
  wait -n || failed=1
  pending=$((pending - 1))
done
for k in $(seq 1 "$count"); do cat "$out/check-$k.log"; done
exit "$failed"
