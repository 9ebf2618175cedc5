#!/usr/bin/env bash
# Builds the RP2040 port, runs it in the rp2040js emulator with a fed ADC
# and an HMC6343 model, checks the streamed log against what was fed (and
# byte for byte against the host port), and prints the cost figures.
# Run from anywhere; needs rustup, cargo and (installed here if missing)
# Node.js >= 18 with npm.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../../.." && pwd)"
sim_ms="${EMU_MS:-3000}"

echo "--- toolchain"
rustup target add thumbv6m-none-eabi >/dev/null
rustup component add llvm-tools >/dev/null 2>&1 || rustup component add llvm-tools-preview >/dev/null
tools="$(rustc --print sysroot)/lib/rustlib/$(rustc -vV | sed -n 's/^host: //p')/bin"
objcopy="$tools/llvm-objcopy"
size="$tools/llvm-size"
nm="$tools/llvm-nm"
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  echo "installing nodejs and npm (apt)"
  if command -v sudo >/dev/null && [ "$(id -u)" != 0 ]; then SUDO=sudo; else SUDO=; fi
  $SUDO apt-get update -qq && $SUDO apt-get install -y -qq nodejs npm >/dev/null
fi
node --version

echo "--- build (its own cargo invocation)"
target_dir="${CARGO_TARGET_DIR:-$here/target}"
(cd "$here" && cargo build --release --target thumbv6m-none-eabi)
elf="$target_dir/thumbv6m-none-eabi/release/inkine-rp2040"
out="$target_dir/emu"
mkdir -p "$out"
"$objcopy" -O binary "$elf" "$out/inkine-rp2040.bin"

echo "--- flash and RAM"
"$size" "$elf"
read -r text data bss < <("$size" "$elf" | awk 'NR==2 {print $1, $2, $3}')
flash=$((text + data))
ram=$((data + bss))
echo "flash ${flash} B ($((flash / 1024)) KiB; target < 64 KiB), static RAM ${ram} B ($((ram / 1024)) KiB; target < 32 KiB)"
[ "$flash" -lt $((64 * 1024)) ] || { echo "flash over budget"; exit 1; }
stack_floor=$("$nm" "$elf" | awk '$3 == "__euninit" {print $1}')

echo "--- emulator (rp2040js, ${sim_ms} ms simulated)"
(cd "$here/emu" && if [ -f package-lock.json ]; then npm ci --no-audit --no-fund --silent; else npm install --no-audit --no-fund --silent; fi)
STACK_FLOOR="0x${stack_floor}" node "$here/emu/run.mjs" "$out/inkine-rp2040.bin" "$out" "$sim_ms" | grep -v 'Unimplemented'

echo "--- check the stream on the host"
(cd "$root" && cargo run --quiet -p inkine-firmware --example emu_check -- "$out")

echo "--- figures"
stack=$(sed -n 's/^stack high-water: \([0-9]*\).*/\1/p' "$out/figures.txt")
echo "RAM with stack high-water: $((ram + stack)) B (target < 32 KiB)"
[ $((ram + stack)) -lt $((32 * 1024)) ] || { echo "RAM over budget"; exit 1; }
line=$(grep '^ticks' "$out/diag.txt" | tail -1)
core_max=$(echo "$line" | sed -n 's/.*core avg [0-9]* max \([0-9]*\).*/\1/p')
echo "tick cost (emulator estimate, SysTick cycles): $line"
echo "core max ${core_max} cycles per 1 ms tick (budget 6600 = 10 % of 1 ms at 66 MHz)"
[ "$core_max" -lt 6600 ] || { echo "tick over budget"; exit 1; }
echo "rp2040 port OK"
