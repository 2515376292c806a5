#!/usr/bin/env bash
# The peer comparison: CasADi (PyPI, in a throwaway virtual environment) builds W1 with SX,
# generates C, gcc -O3 -march=native compiles it; the Rust harness (examples/time_w1.rs,
# built with -C target-cpu=native) times glimit's generated code the same way; the two
# alternate, ROUNDS times each, in one run. Nothing here is committed output; it is not
# part of cargo test or CI. Usage: bench/casadi/run.sh [ROUNDS]
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
rounds=${1:-5}
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
python3 -m venv "$work/venv"
"$work/venv/bin/pip" install --quiet casadi
cd "$work"
"$work/venv/bin/python" "$root/bench/casadi/w1.py" "$root/specs/glimit-symbolic.toml"
gcc -O3 -march=native -o casadi_w1 w1.c "$root/bench/casadi/harness.c"
(cd "$root" && RUSTFLAGS="-C target-cpu=native" CARGO_TARGET_DIR=target/native \
    cargo build --release --example time_w1 >/dev/null 2>&1)
for _ in $(seq "$rounds"); do
    "$root/target/native/release/examples/time_w1"
    ./casadi_w1
done
