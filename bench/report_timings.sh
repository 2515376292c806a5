#!/usr/bin/env bash
# Wall time of `glimit report` and `glimit robust` (default options: 10 000 draws, every
# vertex) on every spec under specs/, with the stage breakdown of `--timings`; optionally
# against an older binary without `--timings` (its total only), the two alternating per spec
# and command so that both see the same load.
#
# Usage: bench/report_timings.sh [OLD_BINARY]
# Environment: CARGO_TARGET_DIR (default target). Not run in CI (no test asserts a time).
set -euo pipefail
cd "$(dirname "$0")/.."

target=${CARGO_TARGET_DIR:-target}
cargo build --release --quiet
new=$target/release/glimit
old=${1:-}
out=$(mktemp -d)

echo "== machine: $(nproc) cores, $(uptime | sed 's/.*load/load/')"
wall() { # COMMAND...: runs it, prints its wall time in seconds
    local t0 t1
    t0=$(date +%s.%N)
    "$@" >/dev/null 2>"$out/stderr"
    t1=$(date +%s.%N)
    python3 -c "print(f'{$t1 - $t0:.2f}')"
}
for spec in specs/*.toml; do
    stem=$(basename "$spec" .toml)
    for cmd in report robust; do
        args=("$cmd" "$spec")
        [[ $cmd == report ]] && args+=(--out "$out/$stem")
        before=-
        [[ -n $old ]] && before=$(wall "$old" "${args[@]}")
        after=$(wall "$new" "${args[@]}" --timings)
        echo "| $stem | $cmd | $before s | $after s |"
        sed 's/^/    /' "$out/stderr"
    done
done
rm -rf "$out"
