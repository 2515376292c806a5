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
bin=target/release/examples/instructions
ir() {
    valgrind --tool=callgrind --callgrind-out-file=/dev/null "$bin" "$1" "$2" 2>&1 \
        | sed -n 's/.*Collected : \([0-9]*\).*/\1/p'
}
printf '%-18s %14s\n' evaluator 'instr/eval'
for e in params generated generated-update reference dynamic w2-generated w2-copy w2-reference w2-dynamic; do
    a=$(ir "$e" "$n")
    b=$(ir "$e" $((2 * n)))
    printf '%-18s %14.1f\n' "$e" "$(echo "($b - $a) / $n" | bc -l)"
done
