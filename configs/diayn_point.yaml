# DIAYN on the point env, as the official METRA code runs DIAYN (--algo metra --inner 0 --unit_length 0
# --dual_reg 0): 2-D skills from N(0, I), a Gaussian discriminator q(z|s'), reward log q(z|s') - log p(z).
# METRA's schedule and hyperparameters (docs/methods.md) with the point env's CPU budget of
# benchmarks/RESULTS.md ("Learning check on the point env"): 2 x 256 networks, training from 2,000
# transitions; 50 epochs of 8 trajectories x 50 steps = 20,000 env steps.
#   sb3-fog train configs/diayn_point.yaml --out runs/diayn_point
# Guided by the stay-north score (FoG's re-weighting of DIAYN, sb3_fog.GuidedDIAYN):
#   sb3-fog train configs/diayn_point.yaml --set method=guided_diayn --out runs/guided_diayn_point
# (DIAYN ignores the score below, as METRA does; it is what guided_diayn multiplies the reward by.)
name: diayn_point
description: DIAYN (METRA code's --inner 0 --unit_length 0 --dual_reg 0) on sb3_fog/PointNav-v0; guided_diayn with stay-north
method: diayn
seed: 0
env:
  id: sb3_fog/PointNav-v0
  skill_dim: 2
  unit_length: false
score:
  name: point_north
  kwargs: {alpha: 0.0}
policy: MlpPolicy
algo_kwargs:
  learning_starts: 2000
  batch_size: 256
  gradient_steps: 50
  buffer_size: 1000000
  policy_kwargs: {net_arch: [256, 256]}
  phi_net_arch: [256, 256]
  device: cpu
epochs: 50
checkpoint_every: 0
eval:
  every: 0
  n_skills: 48
  region: north
progress_bar: false
