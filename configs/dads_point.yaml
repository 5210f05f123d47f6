# DADS on the point env, as the official METRA code runs DADS (--algo dads --inner 0 --unit_length 0
# --dual_reg 0, iod/dads.py): 2-D skills from N(0, I), skill dynamics q(s' - s | s, z) (a Gaussian of
# std 1 over the batch-normalised state difference), reward log q(s'|s,z) - log((q(s'|s,z) +
# sum_i q(s'|s,z_i)) / (L + 1)) with L = 100 prior skills (docs/methods.md, "DADS and guided DADS").
# METRA's schedule and hyperparameters with configs/diayn_point.yaml's CPU budget: 2 x 256 networks,
# training from 2,000 transitions; 50 epochs of 8 trajectories x 50 steps = 20,000 env steps.
#   sb3-fog train configs/dads_point.yaml --out runs/dads_point
# Guided by the stay-north score (FoG's re-weighting of DADS, sb3_fog.GuidedDADS):
#   sb3-fog train configs/dads_point.yaml --set method=guided_dads --out runs/guided_dads_point
# (DADS ignores the score below, as METRA does; it is what guided_dads multiplies the reward by.)
name: dads_point
description: DADS (METRA code's --algo dads --inner 0 --unit_length 0 --dual_reg 0) on sb3_fog/PointNav-v0; guided_dads with stay-north
method: dads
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
  num_alt_samples: 100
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
