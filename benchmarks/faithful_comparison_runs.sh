#!/usr/bin/env bash
# Issue 34's reruns: every comparison of the README's results table on the faithful FoG, in the
# settings of the faithful 5-seed FoG / METRA study (benchmarks/results/halfcheetah_noflip_faithful):
# state HalfCheetah "do not flip over", configs/halfcheetah_noflip.yaml's cpu profile (2,000 epochs =
# 3.2M env steps, 2 x 256, the 8 trajectories of an epoch in 8 envs, evaluations and checkpoints every
# 100 epochs), seeds 0, 1, 2, two runs at a time (a 2-vCPU machine has two real cores):
#
#   1. FoG, METRA, METRA+, LSD, FR-SAC  sweeps/halfcheetah_baselines.yaml                               15 runs
#   2. DoDont, DoDont+                  sweeps/halfcheetah_dodont.yaml                                   6 runs
#   3. alpha = 0.5, 0.8                 sweeps/halfcheetah_ablation_alpha.yaml --settings alpha0.5 alpha0.8 6 runs
#   4. noise b = 0.1, 0.3, 0.5          sweeps/halfcheetah_ablation_noise.yaml --settings b0.1 b0.3 b0.5  9 runs
#   5. the downstream controller (benchmarks/downstream_controller.py) on each skill model of 1-2: one
#      controller per model, 3,000 skill choices, the success rate every 500; the paper's [state, goal]
#      observation, then the time-left variant
#
# FoG (alpha 0, b 0) and METRA are trained again on the same frozen code (the faithful study's settings;
# its models are not kept, and the controller needs them), so every row is matched. DoDont's
# instruction networks are made first, once, from the committed faithful models (FoG and METRA, seed
# 4, 2,000 epochs: models/README.md): "do" = 4 skills of models/halfcheetah_noflip_fog that the
# paper's score (halfcheetah_front_tip_upright, FoG's own) calls upright throughout, "don't" = the 4
# skills of models/halfcheetah_noflip_metra flipped for the most steps; DoDont+ relabels the frame
# pairs by the same score, each verdict kept with probability 0.7 (the paper's ~70% right labels).
# Batch 256 (DoDont: 1024; a CPU step at 1024 took ~5 s). The skill models of these runs are kept
# (model.zip in each run folder) for the downstream controller, which comes after the runs.
#
# The same command starts the runs and resumes them after any interruption (finished runs are
# skipped, a run with a checkpoint resumes), so run it first thing whenever work restarts:
#
#   bash benchmarks/faithful_comparison_runs.sh
#   sb3-fog report /work/runs/faithful_comparison benchmarks/results/halfcheetah_noflip_faithful --out report.md
#
# The runs train from a frozen checkout (a git worktree at COMMIT: benchmarks/frozen_checkout.sh);
# each run folder's sessions.jsonl records which host, CPU and commit trained which steps,
# RUNS/console.log the console of every session.
#
# Environment: COMMIT (the frozen code), FROZEN (its worktree), RUNS (the run folders), PYTHON (an
# interpreter with sb3_fog's dependencies; its own sb3_fog is shadowed by the frozen checkout's).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
COMMIT=${COMMIT:-bb7e5ff}
FROZEN=${FROZEN:-/work/frozen/sb3_fog-$COMMIT}
RUNS=${RUNS:-/work/runs/faithful_comparison}
PYTHON=${PYTHON:-$here/.venv/bin/python}

source "$here/benchmarks/frozen_checkout.sh"  # sets want and packages, or exits
mkdir -p "$RUNS/dodont" "$FROZEN/runs"
# the DoDont sweep names its networks runs/dodont/*.pt, relative to the folder it runs in (ignored by git)
ln -sfn "$RUNS/dodont" "$FROZEN/runs/dodont"
log="$RUNS/console.log"
echo "=== $(date -u +%FT%TZ) $(hostname) from $want; $packages" >> "$log"

sb3_fog() {  # the CLI of the frozen code, in its folder
    (cd "$FROZEN" && OMP_NUM_THREADS=1 MUJOCO_GL=${MUJOCO_GL:-egl} "$PYTHON" -m sb3_fog "$@") >> "$log" 2>&1
}

networks="$RUNS/dodont"
if [ ! -f "$networks/instruction_plus.pt" ]; then
    record=(--env sb3_fog/HalfCheetahFrames-v0 --frames-key frames --keep-score halfcheetah_front_tip_upright --episodes 4)
    sb3_fog dodont record --model models/halfcheetah_noflip_fog/model.zip "${record[@]}" --keep desirable --out "$networks/do.npz"
    sb3_fog dodont record --model models/halfcheetah_noflip_metra/model.zip "${record[@]}" --keep undesirable --out "$networks/dont.npz"
    demos=(--do "$networks/do.npz" --dont "$networks/dont.npz" --batch-size 256 --no-progress)
    sb3_fog dodont train "${demos[@]}" --out "$networks/instruction.pt"
    sb3_fog dodont train "${demos[@]}" --relabel-recorded --out "$networks/instruction_plus.pt"
fi

sweep() {  # NAME [ARGS]: one sweep file's runs (or a part) into RUNS, two at a time
    sb3_fog sweep "configs/sweeps/$1.yaml" --profile cpu --workers 2 --out "$RUNS" "${@:2}"
}
sweep halfcheetah_baselines
sweep halfcheetah_dodont
sweep halfcheetah_ablation_alpha --settings alpha0.5 alpha0.8
sweep halfcheetah_ablation_noise --settings b0.1 b0.3 b0.5

mkdir -p "$RUNS/downstream"
for variant in paper time_left; do  # one file per method and observation; a complete one is skipped
    for method in fog metra metra_plus lsd dodont dodont_plus; do
        out="$RUNS/downstream/${method}_$variant.jsonl"
        [ -f "$out" ] && [ "$(wc -l < "$out")" -ge 3 ] && continue
        rm -f "$out"
        models=()
        for seed in 0 1 2; do models+=(--model "$method" "$RUNS/default-$method-seed$seed/model.zip"); done
        flag=(); [ "$variant" = time_left ] && flag=(--time-left)
        (cd "$FROZEN" && OMP_NUM_THREADS=1 "$PYTHON" benchmarks/downstream_controller.py --steps 3000 --eval-every 500 \
            --seeds 0 "${models[@]}" "${flag[@]}" --out "$out") >> "$log" 2>&1
    done
done
