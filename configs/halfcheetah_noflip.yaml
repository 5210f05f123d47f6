# Paper section 4.1 (figure "state_exp", left): FoG on state-based HalfCheetah with the intention
# "do not flip over"; METRA is the baseline (sweeps/halfcheetah_noflip.yaml runs both, 3 seeds).
# FoG as the paper has it: the paper's LLM-written function as a ready score (|front-tip angle| <=
# 1.57 rad, so a roll stays undesirable for the rest of the episode; halfcheetah_not_flipped is the
# cosine variant), scored every N = 2 states with alpha = 0 (appendix B.3), phi trained on the
# re-weighted objective (FoG's default weighted_phi_objective), the warm-up collected with the initial
# policy (METRA's; sample_policy_at_warmup); 4-D continuous skills (paper's appendix table); METRA's
# hyperparameters (docs/methods.md, "Where the configs' settings come from").
#
# Profiles (pick one: the base has no budget):
#   paper  9,000 epochs x 8 trajectories x 200 steps = 14.4M env steps, 2 x 1024 networks.
#          Our 2-core CPU runs this at ~178 steps/s (benchmarks/RESULTS.md): ~22 hours; use a GPU.
#   cpu    2,000 epochs = 3.2M env steps (22% of the paper's) at 2 x 256, the 8 trajectories of an
#          epoch stepped in 8 envs (200 steps each, then 50 gradient steps: METRA's schedule). Measured
#          2026-12-16 (2-vCPU Xeon, two runs side by side, one torch thread each): 24.5-25.6 min per
#          1,000 epochs. 2,000, not the 1,000 of the runs before: with the paper's objective and score
#          FoG's skills start to spread only after ~900 epochs here, and at 1,000 epochs a quarter of
#          them still flip (seed 0: 27% at 1,000, 4% at 1,600; benchmarks/RESULTS.md, "Faithful FoG").
#
#   sb3-fog train configs/halfcheetah_noflip.yaml --profile cpu [--set method=metra]
name: halfcheetah_noflip
description: FoG vs METRA on state HalfCheetah, intention "do not flip over" (paper section 4.1)
method: fog
env:
  id: sb3_fog/HalfCheetah-v0
  skill_dim: 4
  state_normalization: preset   # METRA's fixed per-dim statistics (sb3_fog/envs/statistics.py)
  score_every: 2                # N = 2 (paper appendix B.3)
score:
  name: halfcheetah_front_tip_upright
  kwargs: {alpha: 0.0}
policy: MlpPolicy
algo_kwargs:
  learning_rate: 1.0e-4
  batch_size: 256
  buffer_size: 1000000
  learning_starts: 10000
  train_freq: [8, episode]
  gradient_steps: 50
  gamma: 0.99
  tau: 0.005
  ent_coef: auto_0.01
  target_entropy: metra
  initial_lambda: 30.0
  dual_slack: 0.001
  policy_kwargs: {net_arch: [1024, 1024]}
  phi_net_arch: [1024, 1024]
eval:
  every: 160000          # every 100 epochs
  n_skills: 48
checkpoint_every: 160000
profiles:
  paper:
    epochs: 9000
    eval.every: 800000
    checkpoint_every: 800000
  cpu:
    epochs: 2000
    algo_kwargs.policy_kwargs: {net_arch: [256, 256]}
    algo_kwargs.phi_net_arch: [256, 256]
    env.n_envs: 8
    algo_kwargs.train_freq: [200, step]
