#!/usr/bin/env bash
# Seeds the fuzz corpus with the golden blobs in the target's sealed form: N, then the blob without
# its CRC (the target appends a fresh one), so mutations start from valid policies.
set -euo pipefail
cd "$(dirname "$0")"
mkdir -p corpus/load
for blob in ../golden/*.blob; do
  name=$(basename "$blob" .blob)
  modules=${name#n}
  modules=${modules%%_*}
  { printf "\\x$(printf %02x "$modules")"; head -c -4 "$blob"; } >"corpus/load/seed_$name"
done
