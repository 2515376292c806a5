#!/usr/bin/env bash
# The Python export (`glimit model SPEC --python`, `--npz`) under python-control >= 0.10 and
# NumPy, in a virtual environment of its own under target/, against glimit's own numbers
# (`--check-values`): names, the .npz's matrices bit for bit against the JSON and the script,
# eigenvalues of every system and of the loop python-control closes itself, and complex
# frequency responses at 0.001-10 Hz. For specs/glimit.toml (closed with the controller glimit designs for it) and the same spec with a [control]
# table. Exits non-zero beyond the tolerances, which are those of .ci/octave_check.sh for the
# same reasons (eigenvalues 1e-7 relative to the spectral radius: the rigid rotation's double
# zero eigenvalue moves by sqrt(eps) ||A||; frequency response 1e-5 relative: the closed loop's
# accelerometer response at 0.001 Hz is a near-cancellation, |G| = 7e-6).
#
# GLIMIT names the binary to use (default: target/release/glimit, built here).
set -euo pipefail
cd "$(dirname "$0")/.."
source .ci/common.sh

out=target/export-check/python
mkdir -p "$out"
python_venv numpy scipy control
hand_tuned_spec "$out/glimit_control.toml"

for spec in specs/glimit.toml "$out/glimit_control.toml"; do
    name=$(basename "$spec" .toml)
    "$GLIMIT" model "$spec" --python >"$out/$name.py"
    "$GLIMIT" model "$spec" --json --npz "$out/$name.npz" --check-values "$out/$name.check.json" \
        >"$out/$name.json"
    echo "python_check: $spec"
    "$venv/bin/python" .ci/python_check.py "$out/$name.py" "$out/$name.npz" "$out/$name.json" \
        "$out/$name.check.json" 1e-7 1e-5
done
