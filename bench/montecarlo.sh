#!/usr/bin/env bash
# The Monte Carlo over the uncertainty set (10 000 draws x 201 frequencies): glimit's
# `analysis::robust::sweep::sweep` (examples/montecarlo.rs) against plain numpy on the same
# closed loops (bench/montecarlo_numpy.py), alternating in one run, ROUNDS times (default 3),
# then the medians and the ratios numpy_time / glimit_time:
#
#   - single thread: glimit with RAYON_NUM_THREADS=1, numpy with OPENBLAS_NUM_THREADS=1;
#   - default: glimit with rayon on 2 threads, numpy with its default BLAS threads.
#
# Usage: bench/montecarlo.sh [ROUNDS [DRAWS]]
# Environment: PYTHON (default /tmp/mcvenv/bin/python; created with numpy, scipy and
# threadpoolctl, mpmath from PyPI if missing), EXPORT (default /tmp/glimit-montecarlo),
# CARGO_TARGET_DIR (default target). Not run in CI.
set -euo pipefail
cd "$(dirname "$0")/.."

rounds=${1:-3}
draws=${2:-10000}
python=${PYTHON:-/tmp/mcvenv/bin/python}
export_dir=${EXPORT:-/tmp/glimit-montecarlo}
target=${CARGO_TARGET_DIR:-target}

if [[ ! -x $python ]]; then
    python3 -m venv "$(dirname "$(dirname "$python")")"
    "$python" -m pip install -q numpy scipy threadpoolctl mpmath
fi

cargo build --release --example montecarlo
bin=$target/release/examples/montecarlo

# numpy's environment: without the OpenBLAS core-type and cache-size overrides, if set.
numpy() { env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE "$@"; }

echo "== machine"
lscpu | grep -E '^(Model name|CPU\(s\)|Thread|L2|L3)' || true
uptime
echo "== export ($draws draws, seed 1)"
RAYON_NUM_THREADS=2 "$bin" --draws "$draws" --export "$export_dir"
numpy "$python" bench/montecarlo_numpy.py "$export_dir" --exact 3 # the check (untimed)

field() { sed -n "s/.*$1=\([^ ]*\).*/\1/p"; }
declare -a g1 g2 n1 nd
for r in $(seq 1 "$rounds"); do
    echo "== round $r ($(uptime | sed 's/.*load/load/'))"
    out=$(RAYON_NUM_THREADS=1 "$bin" --draws "$draws" | tail -1)
    echo "$out"
    g1+=("$(field time_s <<<"$out")")
    out=$(numpy env OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 \
        "$python" bench/montecarlo_numpy.py "$export_dir" --quiet)
    echo "$out"
    n1+=("$(field time_s <<<"$out")")
    out=$(RAYON_NUM_THREADS=2 "$bin" --draws "$draws" | tail -1)
    echo "$out"
    g2+=("$(field time_s <<<"$out")")
    out=$(numpy "$python" bench/montecarlo_numpy.py "$export_dir" --quiet)
    echo "$out"
    nd+=("$(field time_s <<<"$out")")
done

echo "== summary ($draws draws x 201 frequencies, $rounds rounds)"
"$python" - "$draws" "${g1[*]}" "${n1[*]}" "${g2[*]}" "${nd[*]}" <<'EOF'
import statistics, sys
draws = int(sys.argv[1])
g1, n1, g2, nd = ([float(x) for x in a.split()] for a in sys.argv[2:6])
rows = [("glimit, 1 thread", g1), ("numpy, 1 thread", n1),
        ("glimit, 2 threads", g2), ("numpy, default threads", nd)]
print("| run | " + " | ".join(name for name, _ in rows) + " | numpy/glimit 1T | numpy/glimit default |")
print("|---" * (len(rows) + 3) + "|")
for i in range(len(g1)):
    print("| {} | ".format(i + 1) + " | ".join("{:.2f} s".format(t[i]) for _, t in rows)
          + " | {:.2f}x | {:.2f}x |".format(n1[i] / g1[i], nd[i] / g2[i]))
med = [statistics.median(t) for _, t in rows]
print("| median | " + " | ".join("{:.2f} s".format(m) for m in med)
      + " | {:.2f}x | {:.2f}x |".format(med[1] / med[0], med[3] / med[2]))
print("draws/s (medians): " + ", ".join("{} {:.0f}".format(n, draws / m) for (n, _), m in zip(rows, med)))
print("ratio of medians numpy/glimit: single thread {:.2f}x, default threads {:.2f}x; "
      "median of per-round ratios: {:.2f}x, {:.2f}x".format(
          med[1] / med[0], med[3] / med[2],
          statistics.median(a / b for a, b in zip(n1, g1)),
          statistics.median(a / b for a, b in zip(nd, g2))))
EOF
