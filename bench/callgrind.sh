#!/usr/bin/env bash
# Counted instructions per evaluation, independent of machine noise: each evaluator runs
# N and 2N times under callgrind, and (Ir(2N) - Ir(N)) / N is its cost per evaluation
# (start-up and set-up cancel). Needs valgrind (Debian: apt-get install valgrind).
# Usage: bench/callgrind.sh [N]   (default 2000)
set -euo pipefail
cd "$(dirname "$0")/.."
n=${1:-2000}
cargo build --release --example instructions >/dev/null 2>&1
# RUSTFLAGS (for example -C target-cpu=x86-64-v3) select the instruction set measured.
bin=${CARGO_TARGET_DIR:-target}/release/examples/instructions
# callgrind counts a `rep stosb` / `rep movsb` once per byte; glibc uses them for memset and
# memcpy above a size threshold (the fresh plant starts as one 4.6 KB memset). Raising the
# thresholds makes glibc take its vector loops, whose instructions count as they run.
export GLIBC_TUNABLES=glibc.cpu.x86_rep_stosb_threshold=0x1000000:glibc.cpu.x86_rep_movsb_threshold=0x1000000
ir() {
    valgrind --tool=callgrind --callgrind-out-file=/dev/null "$bin" "$1" "$2" 2>&1 \
        | sed -n 's/.*Collected : \([0-9]*\).*/\1/p'
}
printf '%-18s %14s\n' evaluator 'instr/eval'
for e in params generated generated-to generated-update reference dynamic w2-generated w2-copy w2-reference w2-dynamic; do
    a=$(ir "$e" "$n")
    b=$(ir "$e" $((2 * n)))
    printf '%-18s %14.1f\n' "$e" "$(echo "($b - $a) / $n" | bc -l)"
done
