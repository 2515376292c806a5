#!/usr/bin/env bash
# The bare-metal proof: builds the firmware for thumbv7em-none-eabihf, runs it under
# qemu-system-arm on the Cortex-M4 board model mps2-an386, and checks every printed number
# against the same computation on the host (glimit-firmware-host). Installs what it needs:
# the Rust target, and Debian's qemu-system-arm when it is missing. Called by .ci/run.
set -euo pipefail
cd "$(dirname "$0")"
rustup target add thumbv7em-none-eabihf >/dev/null
if ! command -v qemu-system-arm >/dev/null; then
    sudo=""
    [ "$(id -u)" -ne 0 ] && sudo="sudo"
    $sudo apt-get update -qq >/dev/null
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq qemu-system-arm >/dev/null
fi
cargo build -p glimit-firmware --target thumbv7em-none-eabihf --release
elf=target/thumbv7em-none-eabihf/release/glimit-firmware
out=target/qemu-output.txt
timeout 300 qemu-system-arm -cpu cortex-m4 -machine mps2-an386 -nographic \
    -semihosting-config enable=on,target=native -kernel "$elf" | tee "$out" | grep -E "^(stack|done)"
grep -q '^done$' "$out"
cargo run -q -p glimit-firmware-host --release -- "$out" | tail -1
# Code size of the generated evaluation functions the firmware links.
nm --size-sort -S -C "$elf" | grep -E "state_space|sensor_output" | while read -r _ size _ name; do
    printf 'code size %6d bytes  %s\n' "$((16#$size))" "$name"
done
