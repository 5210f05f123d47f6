#!/usr/bin/env bash
# HalfCheetah "do not flip over" at the paper's budget: 9,000 epochs (14.4M env steps) of
# configs/halfcheetah_noflip.yaml's cpu profile (2 x 256, 8 envs, evaluations every 100 epochs,
# checkpoints every 100 epochs: ~3-4 minutes of training), FoG seeds 0, 1, 2 and METRA seed 0, two at a
# time (a 2-vCPU machine has two real cores; a third process slows all). Each run is ~5 h.
#
# The same command starts the runs and resumes them after any interruption (a finished run returns at
# once), so run it first thing whenever work restarts:
#
#   bash benchmarks/paper_budget_runs.sh
#
# The runs train from a frozen checkout of the code (a git worktree at COMMIT, outside this work tree),
# so that code changes cannot reach them; each run folder's sessions.jsonl records which host, CPU
# and commit trained which steps, and RUNS/NAME.log the console of every session.
#
# Environment: COMMIT (the frozen code), FROZEN (its worktree), RUNS (the run folders), PYTHON (an
# interpreter with sb3_fog's dependencies; its own sb3_fog is shadowed by the frozen checkout's, from
# which each run starts: python -m puts the working folder first on the import path).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
COMMIT=${COMMIT:-ba4a65c}
FROZEN=${FROZEN:-/work/frozen/sb3_fog-$COMMIT}
RUNS=${RUNS:-/work/runs/paper_budget}
PYTHON=${PYTHON:-$here/.venv/bin/python}

source "$here/benchmarks/frozen_checkout.sh"  # sets want and packages, or exits
mkdir -p "$RUNS"

run() {  # METHOD SEED: train or resume one run; its console goes to RUNS/METHOD_sSEED.log
    local name="$1_s$2"
    echo "=== $(date -u +%FT%TZ) $(hostname) $name from $want; $packages" >> "$RUNS/$name.log"
    (cd "$FROZEN" && OMP_NUM_THREADS=1 MUJOCO_GL=${MUJOCO_GL:-egl} "$PYTHON" -m sb3_fog train configs/halfcheetah_noflip.yaml \
        --profile cpu --set epochs=9000 --set seed="$2" --set method="$1" --no-progress-bar \
        --out "$RUNS/$name" --resume) >> "$RUNS/$name.log" 2>&1
}

{ run fog 0; run fog 2; } &
{ run metra 0; run fog 1; } &
wait
