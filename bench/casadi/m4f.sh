#!/usr/bin/env bash
# The embedded peer (issue 14 item 5; not CI): CasADi's generated C for W1 in f32 beside
# glimit's generated f32 state_space() / update_state_space() on the Cortex-M4F. CasADi (PyPI,
# in a throwaway virtual environment) generates w1.c for casadi_real = float (w1.py --float);
# arm-none-eabi-gcc compiles it with
#   -O2 -mcpu=cortex-m4 -mfpu=fpv4-sp-d16 -mfloat-abi=hard -mthumb -ffunction-sections -c
# arm-none-eabi-ar archives it; the firmware (examples/cortex-m4f) is built with its feature
# `casadi`, which links that library (GLIMIT_CASADI_LIB), checks CasADi's plant against
# glimit's and counts it as it counts glimit's; the firmware runs under the qemu command of
# examples/cortex-m4f/run.sh. Prints one table: instructions per call, .text, ratios.
#
# Needs python3 (venv, network for PyPI), the Rust target, qemu-system-arm and Debian's
# gcc-arm-none-eabi with libnewlib-arm-none-eabi (CasADi's C includes <math.h>). Missing
# packages are announced and installed with apt-get (through sudo when not root);
# `--no-install` refuses instead and exits 3.
#
# Usage: bench/casadi/m4f.sh [--no-install]
set -euo pipefail
install=1
for arg in "$@"; do
    case "$arg" in
    --no-install) install=0 ;;
    -h | --help)
        sed -n '2,17p' "$0"
        exit 0
        ;;
    *)
        echo "m4f.sh: unknown argument '$arg' (usage: m4f.sh [--no-install])" >&2
        exit 2
        ;;
    esac
done
root="$(cd "$(dirname "$0")/../.." && pwd)"
missing=()
command -v qemu-system-arm >/dev/null || missing+=(qemu-system-arm)
if ! command -v arm-none-eabi-gcc >/dev/null ||
    ! echo '#include <math.h>' | arm-none-eabi-gcc -E -x c - >/dev/null 2>&1; then
    missing+=(gcc-arm-none-eabi libnewlib-arm-none-eabi binutils-arm-none-eabi)
fi
# shellcheck source=../../examples/cortex-m4f/install.sh
. "$root/examples/cortex-m4f/install.sh"
install_missing m4f.sh "$install" "${missing[@]}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
python3 -m venv "$work/venv"
"$work/venv/bin/pip" install --quiet casadi
cd "$work"
"$work/venv/bin/python" "$root/bench/casadi/w1.py" "$root/specs/glimit-symbolic.toml" --float
arm-none-eabi-gcc -O2 -mcpu=cortex-m4 -mfpu=fpv4-sp-d16 -mfloat-abi=hard -mthumb \
    -ffunction-sections -c w1.c -o w1.o
arm-none-eabi-ar rcs libcasadi_w1.a w1.o
echo "arm-none-eabi-gcc: $(arm-none-eabi-gcc -dumpversion); CasADi's w1.o needs:" \
    "$(arm-none-eabi-nm -u w1.o | awk '{print $2}' | tr '\n' ' ')(nothing listed: no libc, no soft-float)"

cd "$root/examples/cortex-m4f"
rustup target add thumbv7em-none-eabihf >/dev/null
GLIMIT_CASADI_LIB="$work/libcasadi_w1.a" cargo build -q -p glimit-firmware \
    --target thumbv7em-none-eabihf --release --features casadi
elf=target/thumbv7em-none-eabihf/release/glimit-firmware
out="$work/qemu-output.txt"
timeout 300 qemu-system-arm -cpu cortex-m4 -machine mps2-an386 -nographic -icount shift=0 \
    -semihosting-config enable=on,target=native -kernel "$elf" >"$out"
grep -q '^done$' "$out" || {
    echo "m4f.sh: the firmware did not finish:" >&2
    grep -E "^(panic|casadi|f32 run|f64 run)" "$out" >&2 || true
    exit 1
}
grep -E "^(calibration|casadi check)" "$out"
# The glimit side of the same firmware is still checked against the host.
host=$(rustc -vV | sed -n 's/^host: //p')
cargo run -q -p glimit-firmware-host --release --target "$host" -- "$out"

count() { sed -n "s/^count f32 $1 \([0-9.]*\) instructions.*/\1/p" "$out"; }
size_of() {
    local hex
    hex=$(nm -S -C "$elf" | awk -v n="$1" '{ s = $2; $1 = $2 = $3 = ""; sub(/^ +/, ""); if ($0 == n) print s }')
    echo $((16#$hex))
}
gen="glimit_firmware_compute::_::<impl glimit_firmware_compute::W1f32>"
to_i=$(count state_space_to)
ss_i=$(count state_space)
up_i=$(count update_state_space)
ca_i=$(count casadi_w1)
# state_space_to() is inlined into the firmware's measured function: its size is that one's.
to_t=$(size_of "glimit_firmware::single::state_space_to")
ss_t=$(size_of "$gen::state_space")
up_t=$(size_of "$gen::update_state_space")
ca_t=$(size_of w1)
echo
echo "W1 plant, f32, Cortex-M4F (qemu mps2-an386 -icount shift=0; 100 calls less 100 empty calls)"
awk -v to_i="$to_i" -v ss_i="$ss_i" -v up_i="$up_i" -v ca_i="$ca_i" \
    -v to_t="$to_t" -v ss_t="$ss_t" -v up_t="$up_t" -v ca_t="$ca_t" 'BEGIN {
    f = "| %-50s | %12.1f | %11d | %-16.3f | %-14.3f |\n"
    printf "| %-50s | %12s | %11s | %-16s | %-14s |\n", "function", "instructions", ".text bytes", "instr. / CasADi", ".text / CasADi"
    printf "|%s|%s|%s|%s|%s|\n", "---", "---:", "---:", "---:", "---:"
    printf f, "glimit state_space_to() (fresh: all 576 entries)", to_i, to_t, to_i / ca_i, to_t / ca_t
    printf f, "glimit state_space() (fresh, returned)", ss_i, ss_t, ss_i / ca_i, ss_t / ca_t
    printf f, "glimit update_state_space() (in place)", up_i, up_t, up_i / ca_i, up_t / ca_t
    printf f, "CasADi w1 (fresh: all 576 entries)", ca_i, ca_t, 1, 1
}'
echo "(goal: glimit <= 0.75x CasADi's instructions)"
