name: halfcheetah_noflip
method: fog
env:
  id: sb3_fog/HalfCheetah-v0
  module: null
  layout: null
  kwargs: {}
  skill_dim: 4
  discrete: false
  score_every: 2
  score_key: null
  state_normalization: preset
  n_envs: 8
  vec_env: dummy
  vec_scoring: false
  wrapper_kwargs: {}
score:
  name: halfcheetah_front_tip_upright
  kwargs:
    alpha: 0.0
description: FoG vs METRA on state HalfCheetah, intention "do not flip over" (paper
  section 4.1)
setting: default
seed: 0
policy: MlpPolicy
algo_kwargs:
  learning_rate: 0.0001
  batch_size: 256
  buffer_size: 1000000
  learning_starts: 10000
  train_freq:
  - 200
  - step
  gradient_steps: 50
  gamma: 0.99
  tau: 0.005
  ent_coef: auto_0.01
  target_entropy: metra
  initial_lambda: 30.0
  dual_slack: 0.001
  policy_kwargs:
    net_arch:
    - 256
    - 256
  phi_net_arch:
  - 256
  - 256
epochs: 9000
total_timesteps: null
trajectories_per_epoch: 8
checkpoint_every: 160000
keep_checkpoints: 1
eval:
  every: 160000
  n_skills: 48
  region: null
  with_score: true
  video_every: 0
  video_skills: 4
  seed: null
torch_threads: 1
progress_bar: false
verbose: 0
