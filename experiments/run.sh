#!/usr/bin/env bash
# The thesis's experiments (docs/EXPERIMENTS.md): `bash experiments/run.sh N` runs experiment N (1-14),
# `bash experiments/run.sh all` every one, `bash experiments/run.sh quantize` re-quantizes every shipped
# float policy on its training task (after a change of the blob format). Training runs go to target/exp/; what ships (policies,
# evaluation reports, plots) to experiments/. Experiments 1-5 use the thesis's settings (`--preset
# thesis`), experiments 6-14 the default `fast` preset with 3 seeds per robot; an interrupted script run
# again resumes each run from its last checkpoint.
set -euo pipefail
cd "$(dirname "$0")/.."
case "${1:-all}" in
  [1-9]|1[0-4]|all|quantize) ;;
  *) echo "usage: $0 1|2|3|4|5|6|7|8|9|10|11|12|13|14|all|quantize" >&2; exit 2 ;;
esac
cargo build --release -q -p snake-tools
snake=target/release/snake
runs=target/exp
mkdir -p "$runs"

train() { # PRESET NAME ARGS...: one training run, its policy and reward curve shipped. A run with a
  # checkpoint resumes (after an interruption it goes on bit for bit; a finished one only exports).
  local preset=$1 name=$2; shift 2
  # Shipped, and not in progress here: done (a fresh checkout has no target/exp). Delete
  # experiments/NAME to train it again.
  if [ -f "experiments/$name/policy.safetensors" ] && [ ! -f "$runs/$name/checkpoint.safetensors" ]; then
    echo "$name: shipped in experiments/$name, not trained again"
    return
  fi
  local resume=()
  [ -f "$runs/$name/checkpoint.safetensors" ] && resume=(--resume)
  "$snake" train --preset "$preset" --out "$runs/$name" "${resume[@]}" "$@"
  mkdir -p "experiments/$name"
  local f
  for f in policy.safetensors policy.blob reward.svg config.json; do
    # An unchanged file keeps its date, so its evaluation reports stand (see evaluate).
    cmp -s "$runs/$name/$f" "experiments/$name/$f" || cp "$runs/$name/$f" "experiments/$name/"
  done
}

evaluate() { # NAME OUT ARGS...: K episodes of a shipped policy, float and quantized
  local name=$1 out=$2; shift 2
  for form in safetensors blob; do
    [ -f "experiments/$name/policy.$form" ] || continue
    # Evaluated since the policy last changed: the report stands (evaluation is seeded).
    if [ "experiments/$name/$out-$form/eval.json" -nt "experiments/$name/policy.$form" ]; then
      continue
    fi
    "$snake" eval --policy "experiments/$name/policy.$form" --out "experiments/$name/$out-$form" "$@"
  done
}

modular() { # NAME ARGS...: a modular actor on the mix 5, 7, 9, 11, evaluated on 5 to 13 modules
  local name=$1; shift
  train fast "$name" --actor modular --mix 5,7,9,11 --steps 600000 "$@"
  for n in 5 6 7 8 9 10 11 12 13; do
    evaluate "$name" "eval-n$n" --modules "$n" --randomise 1 --episodes 20
  done
}

random_faults() { # NAME ARGS...: a modular actor trained with faults drawn at random (seeds 1-3),
  # evaluated fault-free on 9 modules, on experiment 7's unseen draws and on the defective robot
  local name=$1 seed; shift
  for seed in 1 2 3; do
    train fast "$name-s$seed" --actor modular --mix 5,7,9,11 --steps 600000 --seed "$seed" --faults random "$@"
    evaluate "$name-s$seed" eval-n9 --modules 9 --randomise 1 --episodes 20
    evaluate "$name-s$seed" eval-random-faults --modules 9 --faults random --randomise 1 --episodes 20 --seed 1000
    evaluate "$name-s$seed" eval-thesis-faults --modules 11 --faults thesis --randomise 1 --episodes 20
  done
}

case "${1:-all}" in
  1|all)
    train thesis td3-n9-zero --algorithm td3 --modules 9 --randomise 0 --steps 150000 --seed 1
    train thesis sac-n9-zero --algorithm sac --modules 9 --randomise 0 --steps 150000 --seed 1
    "$snake" curves --title "SAC and TD3, 9 modules, zero initial states (fig. 5.1)" \
      --out experiments/fig-5.1-sac-td3.svg TD3="$runs/td3-n9-zero" SAC="$runs/sac-n9-zero"
    evaluate td3-n9-zero eval --modules 9 --randomise 0 --episodes 5
    evaluate sac-n9-zero eval --modules 9 --randomise 0 --episodes 5
    ;;&
  2|all)
    for n in 5 7 9; do
      train thesis "td3-n$n" --algorithm td3 --modules "$n" --randomise 0.5 --steps "$([ "$n" = 9 ] && echo 100000 || echo 80000)" --seed 2
      # The 9-module run goes on from its checkpoint to 250,000 transitions.
      [ "$n" = 9 ] && train thesis td3-n9 --algorithm td3 --modules 9 --randomise 0.5 --steps 250000 --seed 2
      evaluate "td3-n$n" eval-zero --modules "$n" --randomise 0 --episodes 5
      evaluate "td3-n$n" eval-random --modules "$n" --randomise 1 --episodes 10
    done
    ;;&
  3|all)
    train thesis td3-n11-defective --algorithm td3 --modules 11 --faults thesis --randomise 0.5 --steps 100000 --seed 3
    evaluate td3-n11-defective eval --modules 11 --faults thesis --randomise 0.5 --episodes 10
    ;;&
  4|all)
    for s in unseen-1 unseen-2 unseen-3; do
      evaluate td3-n7 "$s" --modules 7 --surface "$s" --randomise 0.5 --episodes 10
    done
    ;;&
  5|all)
    "$snake" gait-search --modules 9 --out experiments/gait-search-n9
    ;;&
  6|all)
    # Issue 15: 5, 7 and 9 modules and the defective robot, 3 seeds each, evaluated from randomised
    # starts (probability 1, 20 episodes); the 7-module policies on the unseen surfaces.
    for seed in 1 2 3; do
      for n in 9 5 7; do
        train fast "fast-n$n-s$seed" --modules "$n" --steps 600000 --seed "$seed"
        evaluate "fast-n$n-s$seed" eval-random --modules "$n" --randomise 1 --episodes 20
      done
      train fast "fast-n11-defective-s$seed" --modules 11 --faults thesis --steps 600000 --seed "$seed"
      evaluate "fast-n11-defective-s$seed" eval-random --modules 11 --faults thesis --randomise 1 --episodes 20
      for s in unseen-1 unseen-2 unseen-3; do
        evaluate "fast-n7-s$seed" "$s" --modules 7 --surface "$s" --randomise 1 --episodes 20
      done
    done
    ;;&
  7|all)
    # Issue 15, point 5: faults drawn at random for every training episode (0-3 yaw joints, each
    # stuck within ±30 deg or unpowered), evaluated on draws it never saw (the trainer's episode
    # seeds are 64-bit random; these are 1000-1019) and on the thesis's defective set. The
    # fault-free policy on the same draws is the baseline.
    evaluate fast-n9-s1 eval-random-faults --modules 9 --faults random --randomise 1 --episodes 20 --seed 1000
    for seed in 1 2 3; do
      train fast "fast-n9-faults-s$seed" --modules 9 --faults random --steps 600000 --seed "$seed"
      evaluate "fast-n9-faults-s$seed" eval-random-faults --modules 9 --faults random --randomise 1 --episodes 20 --seed 1000
      evaluate "fast-n9-faults-s$seed" eval-thesis-faults --modules 9 --faults thesis --randomise 1 --episodes 20
    done
    ;;&
  8|all)
    # Issue 15, point 4: an arc course (4 m radius, turning left), against the straight policy on it.
    evaluate fast-n9-s1 eval-arc --modules 9 --course arc:4 --randomise 1 --episodes 20
    for seed in 1 2 3; do
      train fast "fast-n9-arc-s$seed" --modules 9 --course arc:4 --steps 600000 --seed "$seed"
      evaluate "fast-n9-arc-s$seed" eval-arc --modules 9 --course arc:4 --randomise 1 --episodes 20
    done
    ;;&
  9|all)
    # Issue 15, point 4: SAC against TD3 at equal wall-clock time. `snake bench train` measured the
    # fast preset at 1,254 transitions/s with SAC and 1,647 with TD3 on this 2-core machine, so SAC's
    # share of TD3's 600,000 transitions (experiment 6's fast-n9-s1..s3) is 457,000.
    for seed in 1 2 3; do
      train fast "sac-fast-n9-s$seed" --algorithm sac --modules 9 --steps 457000 --seed "$seed"
      evaluate "sac-fast-n9-s$seed" eval-random --modules 9 --randomise 1 --episodes 20
    done
    ;;&
  10|all)
    # Issue 19: one modular actor trained on 5, 7, 9 and 11 modules at once (4 environments each),
    # evaluated on every length from 5 to 13; 6, 8, 10, 12 and 13 it never saw. modular-sS: the
    # modular actor's default exploration (OU sigma 0.3); modular-ou01-sS: the dense actor's (0.1),
    # which left seeds 1 and 3 stuck; modular-lost-sS: with 0 or 1 lost node (a passive link) per
    # episode in the mix, evaluated with them too. Shipped: modular-s1, modular-s2, modular-s3,
    # modular-ou01-s2 and modular-lost-s1, -s2, -s3 (docs/reconfiguration.md).
    for seed in 1 2 3; do
      modular "modular-s$seed" --seed "$seed"
      modular "modular-ou01-s$seed" --seed "$seed" --config experiments/modular-ou01.json
      modular "modular-lost-s$seed" --seed "$seed" --faults lost:1
      for n in 5 6 7 8 9 10 11 12 13; do
        evaluate "modular-lost-s$seed" "eval-n$n-lost-1" --modules "$n" --faults lost:1 --randomise 1 --episodes 20
      done
    done
    ;;&
  11|all)
    # Issue 15, point 5, again with the modular actor: faults drawn at random in every training
    # episode of the mix (0-3 yaw joints, each stuck within ±30 deg or unpowered), evaluated on
    # experiment 7's unseen draws (seeds 1000-1019, 9 modules) and on the thesis's defective robot
    # (11 modules), and fault-free on 9. The modular actor trained without faults (modular-s3) and
    # with lost nodes (modular-lost-s3) on the same draws are the baselines.
    for name in modular-s3 modular-lost-s3; do
      evaluate "$name" eval-random-faults --modules 9 --faults random --randomise 1 --episodes 20 --seed 1000
    done
    random_faults modular-faults
    ;;&
  12|all)
    # Issue 15, point 5, a third time: experiment 11 with the fault-aware modular actor, whose rows
    # end in each joint's fault flag (stuck or unpowered: what the brain stops driving), evaluated
    # on the same draws.
    random_faults modular-flags --fault-flags
    ;;&
  13|all)
    # Issue 15, point 5, a fourth time: the modular actor with the fault flags and a clock (each
    # joint's phase of a 0.5 Hz travelling wave), on the same draws.
    random_faults modular-clock --clock
    ;;&
  14|all)
    # Issue 15, point 5, a fifth time: a residual actor, its torques added to the steered serpenoid's
    # at the clock's phase, with the flags and the clock, on the same draws.
    random_faults modular-residual --clock --residual
    ;;
  quantize)
    requantize() { # NAME TASK...: the blob again from the shipped float weights, as `snake train` exports it
      local name=$1; shift
      "$snake" quantize --weights "experiments/$name/policy.safetensors" --rollouts 4 \
        --out "experiments/$name/policy.blob" "$@"
    }
    requantize td3-n9-zero --modules 9 --randomise 0
    requantize sac-n9-zero --modules 9 --randomise 0
    for n in 5 7 9; do requantize "td3-n$n" --modules "$n" --randomise 0.5; done
    requantize td3-n11-defective --modules 11 --faults thesis --randomise 0.5
    # The modular actors, on the lengths they trained on, as `snake train --actor modular` exports them.
    for name in modular-s1 modular-s2 modular-s3 modular-ou01-s2; do requantize "$name" --mix 5,7,9,11; done
    for s in 1 2 3; do requantize "modular-lost-s$s" --mix 5,7,9,11 --faults lost:1; done
    for s in 1 2 3; do requantize "modular-faults-s$s" --mix 5,7,9,11 --faults random; done
    for s in 1 2 3; do requantize "modular-flags-s$s" --mix 5,7,9,11 --faults random; done
    for s in 1 2 3; do requantize "modular-clock-s$s" --mix 5,7,9,11 --faults random; done
    # A residual actor is quantized on its base, which its float file names.
    for s in 1 2 3; do requantize "modular-residual-s$s" --mix 5,7,9,11 --faults random; done
    ;;
esac
