name: pixel_point_north
method: metra
env:
  id: sb3_fog/PixelPointFloor-v0
  module: null
  layout: null
  kwargs: {}
  skill_dim: 2
  discrete: false
  unit_length: true
  score_every: 2
  score_key: null
  state_normalization: null
  n_envs: 1
  vec_env: dummy
  vec_scoring: false
  wrapper_kwargs: {}
score:
  name: pixel_point_north_floor
  kwargs:
    alpha: 0.0
description: pixel FoG vs METRA on the point seen from above, frame score "stay on
  the green-blue (north) floor"
setting: default
seed: 0
policy: MultiInputPolicy
algo_kwargs:
  learning_starts: 2000
  batch_size: 64
  buffer_size: 160000
  gradient_steps: 50
  policy_kwargs:
    net_arch:
    - 128
    - 128
    features_extractor_kwargs:
      channels:
      - 8
      - 16
      - 32
  phi_net_arch:
  - 128
  - 128
  phi_cnn_channels:
  - 8
  - 16
  - 32
  device: cpu
epochs: 400
total_timesteps: null
trajectories_per_epoch: 8
checkpoint_every: 20000
keep_checkpoints: 1
eval:
  every: 40000
  n_skills: 48
  region: north
  with_score: true
  video_every: 0
  video_skills: 4
  seed: null
torch_threads: 1
progress_bar: false
verbose: 0
