#!/usr/bin/env bash
# Set up a virtual environment from the project's own files and run a job in it.
#   ./run.sh demo [args]    set up, then the short demo on the embedded point env
#   ./run.sh test [args]    set up, then the test suite
#   ./run.sh benchmarks     set up, then the benchmarks (writes benchmarks/results/)
#   ./run.sh notebooks [args]  set up with the notebooks extra (JupyterLab), then jupyter lab notebooks/
#   ./run.sh setup          only set up
# Each job installs the project with every extra (all: CLIP, kitchen, LLM, reports; dev: the tests' tools).
# Needs only python3 (3.10+). PYTHON and VENV override the interpreter and the venv folder.
set -euo pipefail
cd "$(dirname "$0")"
PYTHON=${PYTHON:-python3}
VENV=${VENV:-.venv}

# The hash of what the install depends on; the venv keeps the hash of its last good install.
install_inputs_hash() {
    cat setup.cfg constraints.txt pyproject.toml | "$PYTHON" -c 'import hashlib, sys; print(hashlib.sha256(sys.stdin.buffer.read()).hexdigest())'
}

# Every feature (setup.cfg's extra "all": CLIP, kitchen, LLM, reports) and the test tools (dev).
EXTRAS=all,dev

# setup [EXTRAS]: install the project with its extras (default: $EXTRAS) unless the venv already has them.
# The stamp holds the inputs' hash and, on its second line, the extras installed with it (a stamp of
# one line: dev): a later job that needs no more extras (./run.sh test after ./run.sh notebooks)
# installs nothing, and an install keeps the extras the venv had.
setup() {
    local stamp="$VENV/.sb3_fog-install-stamp" wanted extras="" needed=${1:-$EXTRAS} had extra missing=0
    wanted=$(install_inputs_hash)
    had=$(sed -n 2p "$stamp" 2>/dev/null || true)
    [ -f "$stamp" ] && had=${had:-dev}
    for extra in ${had//,/ } ${needed//,/ }; do  # what the venv has, then what this job needs, once each
        case ",$extras," in *",$extra,"*) ;; *) extras=${extras:+$extras,}$extra ;; esac
        case ",$had," in *",$extra,"*) ;; *) missing=1 ;; esac
    done
    if [ "$missing" = 0 ] && [ -x "$VENV/bin/python" ] && [ "$(head -n 1 "$stamp" 2>/dev/null)" = "$wanted" ] \
        && "$VENV/bin/python" -c 'import sb3_fog' 2>/dev/null; then
        echo "run.sh: $VENV is up to date with setup.cfg and constraints.txt; no install (delete $stamp to force one)"
        return 0
    fi
    [ -x "$VENV/bin/python" ] || { echo "run.sh: creating $VENV"; "$PYTHON" -m venv "$VENV"; }
    echo "run.sh: installing the project with [$extras] into $VENV (pip, pinned by constraints.txt; the first time takes minutes)"
    rm -f "$stamp"
    "$VENV/bin/python" -m pip install -q -c constraints.txt -e ".[$extras]"
    printf '%s\n%s\n' "$wanted" "$extras" > "$stamp"
}

# The Debian package the judge kit's browser test needs (Chromium: the questionnaire is clicked in
# it). Installed only where this runs as root with apt-get (CI, containers); elsewhere, or with
# SYSTEM_PACKAGES=0, that test skips and says why. (OSMesa is not installed: rendering through
# Debian 12's libosmesa6 crashed with our MuJoCo; EGL is the headless default.)
test_system_packages() {
    [ "${SYSTEM_PACKAGES:-1}" = 1 ] || return 0
    command -v chromium >/dev/null || command -v chromium-browser >/dev/null && return 0
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
        echo "run.sh: installing Debian's chromium for the judge kit's browser test"
        local install=(apt-get install -y -q --no-install-recommends chromium)
        "${install[@]}" >/dev/null 2>&1 || { apt-get update -q >/dev/null 2>&1 && "${install[@]}" >/dev/null 2>&1; } \
            || echo "run.sh: could not install chromium; the browser test will skip"
    else
        echo "run.sh: chromium not installed (needs root and apt-get); the browser test will skip"
    fi
}

job=${1:-}
[ $# -gt 0 ] && shift
case "$job" in
    setup) setup ;;
    demo) setup && MUJOCO_GL=${MUJOCO_GL:-egl} "$VENV/bin/python" -m sb3_fog demo "$@" ;;
    test) setup && test_system_packages && "$VENV/bin/python" -m pytest -n 2 -q "$@" ;;
    notebooks)
        # JupyterLab from the notebooks extra; the kernel is this venv's python (ipykernel, dev extra).
        # In a notebook, SB3_FOG_NOTEBOOK_TINY=1 picks the test suite's tiny budgets.
        setup "$EXTRAS,notebooks" && MUJOCO_GL=${MUJOCO_GL:-egl} "$VENV/bin/jupyter" lab notebooks/ "$@" ;;
    benchmarks)
        setup
        "$VENV/bin/python" benchmarks/learning_point.py
        "$VENV/bin/python" benchmarks/throughput.py ;;
    *) sed -n '2,10p' "$0"; exit 2 ;;
esac
