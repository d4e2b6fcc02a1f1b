#!/usr/bin/env bash
# One build for every command: the features cargo resolves for `cargo run -p snake-tools` and for
# `cargo build --workspace` must equal those of `cargo test --workspace` (dev-dependencies included),
# package by package, or each command compiles much of the workspace again. Prints the packages whose
# features differ, for tools/workspace-hack/Cargo.toml.
set -euo pipefail
cd "$(dirname "$0")/.."

features() {
  cargo tree --quiet "$@" -e normal,build -f '{p} [{f}]' --prefix none | sed 's/ (\*)//' | sort -u
}
tests=$(mktemp)
trap 'rm -f "$tests"' EXIT
features --workspace -e dev > "$tests"
status=0
for selection in "-p snake-tools" "--workspace"; do
  # shellcheck disable=SC2086
  drift=$(features $selection | comm -13 "$tests" -)
  if [[ -n $drift ]]; then
    echo "cargo resolves other features for \`$selection\` than for the workspace's tests:" >&2
    echo "$drift" >&2
    status=1
  fi
done
[[ $status -eq 0 ]] && echo "one build: \`cargo run -p snake-tools\`, \`cargo build --workspace\` and \`cargo test --workspace\` resolve the same features"
exit $status
