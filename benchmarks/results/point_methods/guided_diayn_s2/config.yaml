name: diayn_point
method: guided_diayn
env:
  id: sb3_fog/PointNav-v0
  module: null
  layout: null
  kwargs: {}
  skill_dim: 2
  discrete: false
  unit_length: false
  score_every: 1
  score_key: null
  state_normalization: null
  n_envs: 1
  vec_env: dummy
  vec_scoring: false
  wrapper_kwargs: {}
score:
  name: point_north
  kwargs:
    alpha: 0.0
description: DIAYN (METRA code's --inner 0 --unit_length 0 --dual_reg 0) on sb3_fog/PointNav-v0;
  guided_diayn with stay-north
setting: default
seed: 2
policy: MlpPolicy
algo_kwargs:
  learning_starts: 2000
  batch_size: 256
  gradient_steps: 50
  buffer_size: 1000000
  policy_kwargs:
    net_arch:
    - 256
    - 256
  phi_net_arch:
  - 256
  - 256
  device: cpu
epochs: 50
total_timesteps: null
trajectories_per_epoch: 8
checkpoint_every: 0
keep_checkpoints: 1
eval:
  every: 0
  n_skills: 48
  region: north
  with_score: true
  video_every: 0
  video_skills: 4
  seed: null
torch_threads: 1
progress_bar: false
verbose: 0
