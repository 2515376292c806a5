# Sourced by run.sh and bench/casadi/m4f.sh: `install_missing NAME INSTALL PACKAGE...` installs
# Debian's PACKAGEs with apt-get (through sudo when not root), saying so first, when INSTALL
# is 1; when it is 0 (the caller's --no-install) it says what is missing and exits 3. NAME is
# the calling script's, for the messages. Nothing to do when no PACKAGE is given.
install_missing() {
    local name="$1" install="$2"
    shift 2
    [ "$#" -eq 0 ] && return 0
    if [ "$install" -eq 0 ]; then
        echo "$name: $* not installed and --no-install was given:" \
            "install Debian's $* (or your system's) and run again" >&2
        exit 3
    fi
    local sudo=""
    [ "$(id -u)" -ne 0 ] && sudo="sudo"
    echo "$name: missing $*: installing Debian's with ${sudo:+sudo }apt-get" \
        "(run with --no-install to refuse)" >&2
    $sudo apt-get update -qq >/dev/null
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "$@" >/dev/null
}
