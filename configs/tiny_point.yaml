# A tiny FoG run on the point env ("stay north"), for the tests and for trying the command line.
# Budget: 3 epochs of 8 trajectories x 50 steps = 1,200 env steps; about 5 s on one CPU core.
#   sb3-fog train configs/tiny_point.yaml --out runs/tiny_point
name: tiny_point
description: FoG with the stay-north score on sb3_fog/PointNav-v0, tiny networks and budget
method: fog
seed: 0
env:
  id: sb3_fog/PointNav-v0
  skill_dim: 2
score:
  name: point_north
  kwargs: {alpha: 0.0}
policy: MlpPolicy
algo_kwargs:
  learning_starts: 200
  batch_size: 32
  gradient_steps: 5
  buffer_size: 5000
  policy_kwargs: {net_arch: [32, 32]}
  phi_net_arch: [32, 32]
  device: cpu
epochs: 3
checkpoint_every: 400
eval:
  every: 800
  n_skills: 8
  region: north
progress_bar: false
