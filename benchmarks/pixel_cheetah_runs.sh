#!/usr/bin/env bash
# Issue 31, item 2: pixel Cheetah on a CPU, METRA and FoG with the frame stand-in score "avoid the
# right" (configs/pixel_cheetah_avoid_right.yaml's cpu_small profile: 32 x 32 frames, conv 16-32-64,
# 2 x 256, METRA's state schedule, evaluations and checkpoints every 30 epochs), 1,000 epochs (1.6M env
# steps; the paper's pixel runs: 2,000 epochs of 64 x 64 frames with METRA's full CNN on a GPU), the two
# methods side by side (a 2-vCPU machine has two real cores), seed 0; SEEDS="0 1" for seed 1 too once
# seed 0's skills spread. ~5 h per run alone here (200 epochs took ~1 h).
#
# bf16 CNNs where the CPU has bf16 instructions: chosen when a run starts and kept (a resumed run keeps
# its config; on a host without bf16 a bf16 run stops with a clear error instead of changing arithmetic).
#
# The same command starts the runs and resumes them after any interruption, so run it first thing
# whenever work restarts:
#
#   bash benchmarks/pixel_cheetah_runs.sh
#   sb3-fog report /work/runs/pixel_cheetah --skills
#
# Frozen checkout and environment variables as in paper_budget_runs.sh (COMMIT, FROZEN, RUNS, PYTHON).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
COMMIT=${COMMIT:-168c409}
FROZEN=${FROZEN:-/work/frozen/sb3_fog-$COMMIT}
RUNS=${RUNS:-/work/runs/pixel_cheetah}
PYTHON=${PYTHON:-$here/.venv/bin/python}
SEEDS=${SEEDS:-0}

source "$here/benchmarks/frozen_checkout.sh"  # sets want and packages, or exits
mkdir -p "$RUNS"

run() {  # METHOD SEED: train or resume one run; its console goes to RUNS/METHOD_sSEED.log
    local name="$1_s$2" bf16
    if [ -f "$RUNS/$name/config.yaml" ]; then  # keep what the run started with
        bf16=$(grep -q "bf16_cnns: true" "$RUNS/$name/config.yaml" && echo true || echo false)
    else
        bf16=$(cd "$FROZEN" && "$PYTHON" -c 'from sb3_fog.metra.policies import cpu_has_bf16; print(str(cpu_has_bf16()).lower())')
    fi
    echo "=== $(date -u +%FT%TZ) $(hostname) $name from $want; $packages; bf16_cnns=$bf16" >> "$RUNS/$name.log"
    (cd "$FROZEN" && OMP_NUM_THREADS=1 MUJOCO_GL=${MUJOCO_GL:-egl} "$PYTHON" -m sb3_fog train configs/pixel_cheetah_avoid_right.yaml \
        --profile cpu_small --set epochs=1000 --set seed="$2" --set method="$1" --set algo_kwargs.bf16_cnns="$bf16" \
        --no-progress-bar --out "$RUNS/$name" --resume) >> "$RUNS/$name.log" 2>&1
}

for seed in $SEEDS; do
    run metra "$seed" &
    run fog "$seed" &
    wait
done
