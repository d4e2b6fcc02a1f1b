#!/usr/bin/env bash
# The Python package (python/, `snake_gym`): gymnasium's checker, parity with the Rust environment, the
# bad-argument cases and the export path to the firmware, under pytest in a virtual environment that
# this script makes (target/python-venv), without torch. The extension module is the workspace's own
# release build (a maturin build would resolve other features and compile the simulator again); a
# user's `pip install ./python` builds the same crate as a wheel, which python/examples/smoke.sh checks.
set -euo pipefail
cd "$(dirname "$0")/.."

if ! python3 -c 'import venv, ensurepip' 2>/dev/null; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq python3 python3-venv >/dev/null
fi
venv=target/python-venv
[[ -x $venv/bin/python ]] || python3 -m venv "$venv"
"$venv/bin/pip" install -q --disable-pip-version-check gymnasium numpy pytest safetensors

cargo build --quiet --release --workspace --lib --bins
pkg=$(mktemp -d)
trap 'rm -rf "$pkg"' EXIT
cp -r python/snake_gym "$pkg/"
cp target/release/lib_core.so "$pkg/snake_gym/_core.abi3.so"

CI=${CI:-true} SNAKE_BIN=$PWD/target/release/snake PYTHONPATH=$pkg "$venv/bin/python" -m pytest -q -p no:cacheprovider python/tests
# From the copy: a script's own folder comes first on Python's path, and python/ has no extension module.
cp python/bench.py "$pkg/"
"$venv/bin/python" "$pkg/bench.py" --repeats 1 --steps 100
