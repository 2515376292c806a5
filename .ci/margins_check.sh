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
source .ci/common.sh

out=target/export-check/margins
mkdir -p "$out"
python_venv numpy scipy control slycot
hand_tuned_spec "$out/glimit_lead.toml"

for spec in specs/*.toml "$out/glimit_lead.toml"; do
    name=$(basename "$spec" .toml)
    "$GLIMIT" model "$spec" --json >"$out/$name.model.json"
    # Ten Monte Carlo draws: the margins are of the nominal loop; the draws do not change it.
    "$GLIMIT" robust "$spec" --json --draws 10 >"$out/$name.controller.json"
    echo "margins_check: $spec"
    "$venv/bin/python" .ci/margins_check.py "$out/$name.model.json" "$out/$name.controller.json" 1e-6
done
