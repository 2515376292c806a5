#!/usr/bin/env bash
# The bare-metal proof: builds the firmware for thumbv7em-none-eabihf (with the controller
# `glimit report specs/glimit.toml` designs, generated at compile time), runs it under
# qemu-system-arm on the Cortex-M4 board model mps2-an386 with `-icount shift=0` (one
# instruction = 1 ns of virtual time, so SysTick counts instructions deterministically),
# checks every control step against the host (glimit-firmware-host), and prints the
# instruction counts, stacks and code sizes. Called by .ci/run.
#
# Needs the Rust target (added with rustup) and qemu-system-arm. When qemu is missing it says
# so and installs Debian's qemu-system-arm with apt-get (through sudo when not root);
# `--no-install` refuses instead and exits 3.
#
# Usage: examples/cortex-m4f/run.sh [--no-install]
set -euo pipefail
install=1
for arg in "$@"; do
    case "$arg" in
    --no-install) install=0 ;;
    -h | --help)
        sed -n '2,13p' "$0"
        exit 0
        ;;
    *)
        echo "run.sh: unknown argument '$arg' (usage: run.sh [--no-install])" >&2
        exit 2
        ;;
    esac
done
cd "$(dirname "$0")"
rustup target add thumbv7em-none-eabihf >/dev/null
# shellcheck source=install.sh
. ./install.sh
missing=()
command -v qemu-system-arm >/dev/null || missing+=(qemu-system-arm)
install_missing run.sh "$install" "${missing[@]}"
cargo build -p glimit-firmware --target thumbv7em-none-eabihf --release
elf=target/thumbv7em-none-eabihf/release/glimit-firmware
out=target/qemu-output.txt
timeout 300 qemu-system-arm -cpu cortex-m4 -machine mps2-an386 -nographic -icount shift=0 \
    -semihosting-config enable=on,target=native -kernel "$elf" | tee "$out" |
    grep -E "^(calibration|count|stack|done)"
grep -q '^done$' "$out"
# The host checker with an explicit --target too, so that it shares the build-time units
# (compute's build script, which designs the controller, and its glimit) with the firmware.
host=$(rustc -vV | sed -n 's/^host: //p')
cargo run -q -p glimit-firmware-host --release --target "$host" -- "$out"
# Code size (.text) of the generated evaluation functions the firmware links, then of each
# measured function with everything it calls (text-size.py, from llvm-objdump's disassembly;
# skipped without llvm-objdump).
nm --size-sort -S -C "$elf" | grep -E "W1(f32)?>::(update_state_space|state_space|state_space_to|sensor_output)$" |
    while read -r _ size _ name; do
        printf 'code size %6d bytes  %s\n' "$((16#$size))" "$name"
    done
if command -v llvm-objdump >/dev/null && command -v python3 >/dev/null; then
    fns=()
    for f in step control set_mass discretize update state_space_to state_space sensor_output; do
        fns+=("glimit_firmware::double::$f" "glimit_firmware::single::$f")
    done
    ./text-size.py "$elf" "${fns[@]}"
else
    echo "code size: llvm-objdump (or python3) is missing: the call-graph sizes are skipped"
fi
size -A "$elf" | awk '$1 == ".text" { printf "code size %6d bytes  .text (the whole firmware)\n", $2 }'
