#!/usr/bin/env bash
# glimit's classical margins (controller.json's `margins`: every gain and phase crossover, the
# phase, delay and disk margins) against python-control's `stability_margins` and
# `disk_margins` on the exported loop, channel by channel, to 1e-6 relative, for every spec
# under specs/ (with its own design) and for the reference spec with a hand-tuned [control]
# whose loops have a low-frequency gain crossover where the phase leads (a negative phase
# margin on a stable loop). The venv of .ci/python_check.sh, with slycot for python-control's
# state-space to transfer-function conversion.
#
# GLIMIT names the binary to use (default: target/release/glimit, built here).
set -euo pipefail
cd "$(dirname "$0")/.."

GLIMIT=${GLIMIT:-target/release/glimit}
if [ "$GLIMIT" = target/release/glimit ]; then
    cargo build --release --quiet
fi
out=target/export-check/margins
venv=target/export-check/python-venv
mkdir -p "$out"
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
fi
"$venv/bin/pip" install --quiet numpy scipy control slycot

cp specs/glimit.toml "$out/glimit_lead.toml"
printf '\n[control]\nposition_hz = 0.008\nacceleration_hz = 1.0\nleak_hz = 0.0001\ncancellation = 1.0\n' \
    >>"$out/glimit_lead.toml"

for spec in specs/*.toml "$out/glimit_lead.toml"; do
    name=$(basename "$spec" .toml)
    "$GLIMIT" model "$spec" --json >"$out/$name.model.json"
    # Ten Monte Carlo draws: the margins are of the nominal loop; the draws do not change it.
    "$GLIMIT" robust "$spec" --json --draws 10 >"$out/$name.controller.json"
    echo "margins_check: $spec"
    "$venv/bin/python" .ci/margins_check.py "$out/$name.model.json" "$out/$name.controller.json" 1e-6
done
