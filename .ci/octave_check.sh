#!/usr/bin/env bash
# The MATLAB/Octave export (`glimit model SPEC --matlab`) run under GNU Octave with its control
# package, against glimit's own numbers (`--check-values`, computed by glimit, not by Octave):
# the signal names against the JSON's `meta`, the eigenvalues of sys, sys_sensor, K and sys_cl
# and of the loop Octave closes itself (feedback of sys_sensor and K), and the complex
# frequency responses at 0.001-10 Hz. For specs/glimit.toml (its systems closed with the
# controller glimit designs for it) and the same spec with a [control] table. Exits non-zero on a difference beyond the tolerances:
#
#  - eigenvalues, |lambda_octave - lambda_glimit| / spectral radius <= 1e-7: the reference
#    spec's point umbilicals leave a rigid rotation, a double zero eigenvalue with a 2x2 Jordan
#    block, which any backward-stable solver moves by about sqrt(eps) * ||A|| = 1.5e-8 * ||A||
#    (measured: 1.4e-8); simple eigenvalues agree to 1e-13.
#  - frequency response, |G_octave - G_glimit| / |G_glimit| <= 1e-5: the worst point is the
#    closed loop's accelerometer response to base acceleration at 0.001 Hz, |G| = 7e-6, the
#    near-cancellation of the O(1) feedthrough A_1 R0'' and the platform's response, with
#    jw I - A nearly singular next to the integrators (measured: 5.5e-7; Octave's own dense
#    solve gives the same); elsewhere the two agree to 1e-10 or better.
#
# When octave or its control package is missing it says so and installs Debian's octave and
# octave-control with apt-get (through sudo when not root); `--no-install` refuses instead and
# exits 3. GLIMIT names the binary to use (default: target/release/glimit, built here).
#
# Usage: .ci/octave_check.sh [--no-install]
set -euo pipefail
cd "$(dirname "$0")/.."
install=1
for arg in "$@"; do
    case "$arg" in
    --no-install) install=0 ;;
    *)
        echo "octave_check: unknown argument '$arg' (usage: octave_check.sh [--no-install])" >&2
        exit 2
        ;;
    esac
done

if ! command -v octave >/dev/null || ! dpkg -s octave-control >/dev/null 2>&1; then
    if [ "$install" -eq 0 ]; then
        echo "octave_check: octave or octave-control is missing and --no-install was given" >&2
        exit 3
    fi
    sudo=""
    [ "$(id -u)" -ne 0 ] && sudo="sudo"
    echo "octave_check: octave or octave-control is missing: installing Debian's octave and" \
        "octave-control with ${sudo:+sudo }apt-get (run with --no-install to refuse)" >&2
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends \
        octave octave-control >/dev/null
fi
GLIMIT=${GLIMIT:-target/release/glimit}
if [ "$GLIMIT" = target/release/glimit ]; then
    cargo build --release --quiet
fi

out=target/export-check/octave
mkdir -p "$out"
cp specs/glimit.toml "$out/glimit_control.toml"
printf '\n[control]\nposition_hz = 0.008\nacceleration_hz = 1.0\nleak_hz = 0.0001\ncancellation = 1.0\n' \
    >>"$out/glimit_control.toml"

for spec in specs/glimit.toml "$out/glimit_control.toml"; do
    name=$(basename "$spec" .toml)
    "$GLIMIT" model "$spec" --matlab >"$out/$name.m"
    "$GLIMIT" model "$spec" --json --check-values "$out/$name.check.json" >"$out/$name.json"
    echo "octave_check: $spec"
    octave --no-gui --no-window-system --quiet --eval \
        "addpath('.ci'); octave_check('$out/$name.m', '$out/$name.json', '$out/$name.check.json', 1e-7, 1e-5); exit(0)"
done
