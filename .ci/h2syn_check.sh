#!/usr/bin/env bash
# The model-based reference's H2 synthesis against python-control's h2syn (SLICOT's SB10HD
# through slycot) on the same generalized plant, for every spec under specs/: the closed
# loop's H2 norm and its poles, each to 1e-6 relative. The venv of .ci/python_check.sh.
#
# GLIMIT names the binary to use (default: target/release/glimit, built here).
set -euo pipefail
cd "$(dirname "$0")/.."
source .ci/common.sh

out=target/export-check/h2syn
mkdir -p "$out"
python_venv numpy scipy control slycot

for spec in specs/*.toml; do
    name=$(basename "$spec" .toml)
    # Ten Monte Carlo draws: the synthesis does not depend on them.
    "$GLIMIT" design "$spec" --reference --draws 10 --plant "$out/$name.plant.json" >"$out/$name.txt"
    echo "h2syn_check: $spec"
    "$venv/bin/python" .ci/h2syn_check.py "$out/$name.plant.json" 1e-6
done
