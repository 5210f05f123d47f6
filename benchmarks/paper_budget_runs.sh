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

# a worktree whose registration was lost (a new clone of this repository): repair it, else make it again
# at the same commit (same code; the run folders live elsewhere and resume as they were)
if [ -d "$FROZEN" ] && ! git -C "$FROZEN" rev-parse HEAD >/dev/null 2>&1; then
    git -C "$here" worktree repair "$FROZEN" >/dev/null 2>&1 || true
    if ! git -C "$FROZEN" rev-parse HEAD >/dev/null 2>&1; then
        mv "$FROZEN" "$FROZEN.broken.$(date +%s)"
        git -C "$here" worktree prune
    fi
fi
if [ ! -d "$FROZEN" ]; then
    mkdir -p "$(dirname "$FROZEN")"
    git -C "$here" worktree add --detach "$FROZEN" "$COMMIT"
fi
want=$(git -C "$here" rev-parse "$COMMIT^{commit}")
[ "$(git -C "$FROZEN" rev-parse HEAD)" = "$want" ] || { echo "paper_budget_runs: $FROZEN is not at $COMMIT" >&2; exit 1; }
[ -z "$(git -C "$FROZEN" status --porcelain --untracked-files=no)" ] || { echo "paper_budget_runs: $FROZEN has changes" >&2; exit 1; }
imported=$(cd "$FROZEN" && "$PYTHON" -c 'import sb3_fog; print(sb3_fog.__file__)')
[ "$imported" = "$FROZEN/sb3_fog/__init__.py" ] || { echo "paper_budget_runs: runs would import $imported" >&2; exit 1; }
mkdir -p "$RUNS"
# the libraries beside the frozen code (they come from PYTHON's environment, not from the worktree)
packages=$(cd "$FROZEN" && "$PYTHON" -c 'import importlib.metadata as m; print(" ".join(f"{p}=={m.version(p)}" for p in ("torch", "numpy", "stable-baselines3", "gymnasium", "mujoco")))')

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
