#!/usr/bin/env bash
# Flashing-ready images for the STM32G474 (firmware/ports/stm32g474): builds the joint and the brain
# in release for thumbv7em-none-eabihf, writes .elf, .bin and .hex of each into target/mcu/, and
# prints their sizes against the goals: flash = text + data, RAM = data + bss (+ .uninit). Fails if
# a goal is exceeded.
set -euo pipefail
cd "$(dirname "$0")/.."

if ! command -v arm-none-eabi-objcopy >/dev/null || ! command -v arm-none-eabi-size >/dev/null; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq binutils-arm-none-eabi >/dev/null
fi

port=firmware/ports/stm32g474
# The paths below assume the port's own target folder, whatever the environment says.
(cd "$port" && CARGO_TARGET_DIR=target cargo build --release --quiet --bins)

out=target/mcu
mkdir -p "$out"
status=0
# name, flash goal and RAM goal in bytes
for image in "joint $((64 * 1024)) $((16 * 1024))" "brain $((128 * 1024)) $((96 * 1024))"; do
  read -r name flash_goal ram_goal <<<"$image"
  elf="$port/target/thumbv7em-none-eabihf/release/$name"
  cp "$elf" "$out/$name.elf"
  arm-none-eabi-objcopy -O binary "$elf" "$out/$name.bin"
  arm-none-eabi-objcopy -O ihex "$elf" "$out/$name.hex"
  # Berkeley format: text (code, vectors, rodata), data, bss (with .uninit).
  read -r text data bss _ < <(arm-none-eabi-size -B "$elf" | tail -n 1)
  flash=$((text + data))
  ram=$((data + bss))
  verdict=ok
  if ((flash > flash_goal || ram > ram_goal)); then
    verdict=OVER
    status=1
  fi
  awk -v n="$name" -v f="$flash" -v fg="$flash_goal" -v r="$ram" -v rg="$ram_goal" -v v="$verdict" 'BEGIN {
    printf "size %-5s flash %6d B (%5.1f KiB of %3d KiB)  RAM %6d B (%4.1f KiB of %2d KiB)  %s\n",
      n, f, f / 1024, fg / 1024, r, r / 1024, rg / 1024, v
  }'
done
ls -l "$out"
exit "$status"
