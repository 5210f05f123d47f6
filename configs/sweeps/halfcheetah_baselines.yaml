# The paper's Figure 4 comparison on state HalfCheetah "do not flip over", the methods that need
# nothing but a config: FoG, METRA, METRA+ (METRA's reward times the paper's r_run - r_flip clipped
# to [0, 1], phi re-weighted as FoG's), LSD, FR-SAC (SAC on the not-flipped score as reward, METRA's
# schedule for the same number of gradient steps, METRA's warm-up and terminal last step: FRSAC's
# defaults). Issue 34 changed METRA+'s score (it was (r_run - r_flip + 1) / 2, speed either way:
# `score.kwargs.rescaled: true`) and FR-SAC's warm-up and last step; the committed results of both
# ran before that. DoDont and DoDont+ need demonstration videos and a trained instruction
# network first: docs/experiments.md, "DoDont on HalfCheetah". 3 seeds at the cpu profile with
# `--set epochs=1000`; FoG and METRA share their folders' names with sweeps/halfcheetah_noflip.yaml,
# so pointing both at one --out reuses finished runs (copy benchmarks/results/halfcheetah_noflip/
# default-* into it to reuse the committed ones). The base's cpu profile steps the 8 trajectories of
# an epoch in 8 envs (the same schedule: 200 steps of each, then 50 gradient steps), which measured
# 22-32 min per run for METRA+ and LSD, 17 for FR-SAC, two at a time on our 2 cores (1 env: 32-42 min).
# Since 2026-12-16 the base is FoG as the paper has it (paper score, N = 2, phi on the re-weighted
# objective, policy warm-up, 2,000 epochs); the baselines' committed results (benchmarks/RESULTS.md) ran
# before that, at 1,000 epochs (--set epochs=1000; their config.yaml files say with what). METRA+'s hand-written reward and FR-SAC's reward score
# every state (score_every 1), as they did.
#   sb3-fog sweep configs/sweeps/halfcheetah_baselines.yaml --workers 2 --out runs/halfcheetah_noflip
name: halfcheetah_baselines
base: ../halfcheetah_noflip.yaml
profile: cpu
seeds: [0, 1, 2]
methods:
  fog: {}
  metra: {}
  metra_plus: {score: {name: halfcheetah_run_minus_flip}, env.score_every: 1}
  lsd: {}
  fr_sac:  # SAC's own arguments only (no phi, no dual), METRA's schedule; SAC on raw states
    env.state_normalization: null
    env.score_every: 1
    algo_kwargs:
      learning_rate: 1.0e-4
      batch_size: 256
      buffer_size: 1000000
      learning_starts: 10000
      train_freq: [200, step]
      gradient_steps: 50
      gamma: 0.99
      tau: 0.005
      ent_coef: auto_0.01
      policy_kwargs: {net_arch: [256, 256]}
