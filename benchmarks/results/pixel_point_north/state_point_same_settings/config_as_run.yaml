name: diag_state_point
description: state FoG at the pixel run's hyperparameters
method: fog
seed: 0
env: {id: sb3_fog/PointNav-v0, skill_dim: 2, score_every: 2}
score: {name: point_north, kwargs: {alpha: 0.0}}
policy: MlpPolicy
algo_kwargs: {learning_starts: 2000, batch_size: 64, buffer_size: 160000, gradient_steps: 50, policy_kwargs: {net_arch: [128, 128]}, phi_net_arch: [128, 128], device: cpu}
epochs: 400
checkpoint_every: 0
eval: {every: 40000, n_skills: 48, region: north}
torch_threads: 1
progress_bar: false
