#!/usr/bin/env bash
# One-shot GPU check of pixel METRA, pixel FoG (CLIP ViT-L-14, N = 2, 1, 10) and state METRA: see
# benchmarks/gpu_check.py. Arguments pass through to it; the device is picked there (cuda if torch
# sees one, else cpu; --device overrides). It stops itself within --budget-s (default 480 s).
#
#   bash benchmarks/gpu_check.sh                               # -> benchmarks/results/gpu_check.json
#   bash benchmarks/gpu_check.sh --tiny --out /tmp/gpu.json    # the same code paths in seconds on a CPU
#
# PYTHON picks the interpreter (default: the repository's .venv, else python3 on the PATH).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(dirname "$here")"
# MuJoCo reads MUJOCO_GL once, at import: headless EGL unless the caller chose another backend.
export MUJOCO_GL="${MUJOCO_GL:-egl}"
export PYTHONPATH="$root${PYTHONPATH:+:$PYTHONPATH}"

python="${PYTHON:-}"
if [[ -z "$python" ]]; then
    if [[ -x "$root/.venv/bin/python" ]]; then
        python="$root/.venv/bin/python"
    else
        python="$(command -v python3 || command -v python)"
    fi
fi

cd "$root"
exec "$python" "$here/gpu_check.py" "$@"
