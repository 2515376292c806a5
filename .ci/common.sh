# Shared by the export and margin checks (sourced, not run): the binary, the Python venv,
# and the hand-tuned [control] both compare.

# GLIMIT names the binary to use (default: target/release/glimit, built here).
GLIMIT=${GLIMIT:-target/release/glimit}
if [ "$GLIMIT" = target/release/glimit ]; then
    cargo build --release --quiet
fi

# The checks' virtual environment (under target/), with the packages named installed.
venv=target/export-check/python-venv
python_venv() {
    if [ ! -x "$venv/bin/python" ]; then
        python3 -m venv "$venv"
    fi
    "$venv/bin/pip" install --quiet "$@"
}

# specs/glimit.toml with a hand-tuned [control] (no design runs; its loops have a
# low-frequency gain crossover where the phase leads), written to PATH.
hand_tuned_spec() {
    cp specs/glimit.toml "$1"
    printf '\n[control]\nposition_hz = 0.008\nacceleration_hz = 1.0\nleak_hz = 0.0001\ncancellation = 1.0\n' \
        >>"$1"
}
