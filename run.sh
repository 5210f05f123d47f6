#!/usr/bin/env bash
# Set up a virtual environment from the project's own files and run a job in it.
#   ./run.sh demo [args]    set up, then the short demo on the embedded point env
#   ./run.sh test [args]    set up, then the test suite
#   ./run.sh benchmarks     set up, then the benchmarks (writes benchmarks/results/)
#   ./run.sh setup          only set up
# Needs only python3 (3.10+). PYTHON and VENV override the interpreter and the venv folder.
set -euo pipefail
cd "$(dirname "$0")"
PYTHON=${PYTHON:-python3}
VENV=${VENV:-.venv}

setup() {
    [ -x "$VENV/bin/python" ] || "$PYTHON" -m venv "$VENV"
    "$VENV/bin/python" -m pip install -q -c constraints.txt -e ".[dev]"
}

job=${1:-}
[ $# -gt 0 ] && shift
case "$job" in
    setup) setup ;;
    demo) setup && MUJOCO_GL=${MUJOCO_GL:-egl} "$VENV/bin/python" -m sb3_fog.demo "$@" ;;
    test) setup && "$VENV/bin/python" -m pytest -n 2 -q "$@" ;;
    benchmarks)
        setup
        "$VENV/bin/python" benchmarks/learning_point.py
        "$VENV/bin/python" benchmarks/throughput.py ;;
    *) sed -n '2,8p' "$0"; exit 2 ;;
esac
