# Paper section 4.1 (figure "state_exp", left): FoG on state-based HalfCheetah with the intention
# "do not flip over"; METRA is the baseline (sweeps/halfcheetah_noflip.yaml runs both, 3 seeds).
# Score: the paper's LLM-written function as a ready score (torso upright: cos(pitch) >= 0, see the
# README's "Scores"); alpha = 0; 4-D continuous skills (paper's appendix table); METRA's
# hyperparameters (DESIGN.md section 2).
#
# Profiles (pick one: the base has no budget):
#   paper  9,000 epochs x 8 trajectories x 200 steps = 14.4M env steps, 2 x 1024 networks.
#          Our 2-core CPU runs this at ~178 steps/s (benchmarks/RESULTS.md): ~22 hours; use a GPU.
#   cpu    1,500 epochs = 2.4M env steps at 2 x 256. Measured (benchmarks/RESULTS.md): 1,000 epochs took
#          41-42 min per run with two runs side by side on our 2 cores (one torch thread each), so
#          1,500 epochs take about an hour. With the preset state normalisation the skills spread over
#          tens of cells by epoch 300 and METRA's flips show from epoch 200 on.
#
#   sb3-fog train configs/halfcheetah_noflip.yaml --profile cpu [--set method=metra]
name: halfcheetah_noflip
description: FoG vs METRA on state HalfCheetah, intention "do not flip over" (paper section 4.1)
method: fog
env:
  id: sb3_fog/HalfCheetah-v0
  skill_dim: 4
  state_normalization: preset   # METRA's fixed per-dim statistics (sb3_fog/envs/statistics.py)
score:
  name: halfcheetah_not_flipped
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
    epochs: 1500
    algo_kwargs.policy_kwargs: {net_arch: [256, 256]}
    algo_kwargs.phi_net_arch: [256, 256]
