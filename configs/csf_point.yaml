# CSF on the point env, as its official code runs it (Princeton-RL/contrastive-successor-features,
# scripts/pretrain/csf/csf_ant.sh: --algo metra_sf --log_sum_exp 1 --sample_new_z 1 --num_negative_z 256
# --infonce_lam 5.0 --turn_off_dones 1): 2-D unit-length skills, phi on the contrastive objective
# (phi(s') - phi(s))^T z - 5 logsumexp over 256 prior skills, no dual lambda; twin successor-feature
# critics psi(s, a, z) in R^2 with Q = psi^T z (docs/methods.md, "CSF and guided CSF").
# METRA's schedule and hyperparameters with configs/diayn_point.yaml's CPU budget: 2 x 256 networks,
# training from 2,000 transitions; 50 epochs of 8 trajectories x 50 steps = 20,000 env steps.
#   sb3-fog train configs/csf_point.yaml --out runs/csf_point
# Guided by the stay-north score (FoG's re-weighting of CSF, sb3_fog.GuidedCSF):
#   sb3-fog train configs/csf_point.yaml --set method=guided_csf --out runs/guided_csf_point
# (CSF ignores the score below, as METRA does; it is what guided_csf multiplies the reward by.)
name: csf_point
description: CSF (official code's metra_sf with log_sum_exp, infonce_lam 5) on sb3_fog/PointNav-v0; guided_csf with stay-north
method: csf
seed: 0
env:
  id: sb3_fog/PointNav-v0
  skill_dim: 2
score:
  name: point_north
  kwargs: {alpha: 0.0}
policy: MlpPolicy
algo_kwargs:
  learning_starts: 2000
  batch_size: 256
  gradient_steps: 50
  buffer_size: 1000000
  infonce_lambda: 5.0
  num_negatives: 256
  turn_off_dones: true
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
