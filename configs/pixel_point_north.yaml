# Pixel FoG on a CPU: the point seen from above on a two-coloured floor (sb3_fog/PixelPointFloor-v0:
# 32 x 32 RGB frames of [-25, 25]^2, green-blue north of y = 0, yellow-orange south, the point a white
# one-pixel blob, walls at the frame's edge so that every state is seen), intention "stay on the green-blue floor" scored from the frame alone by the CPU
# stand-in for CLIP (`pixel_point_north_floor`: the floor colour in a ring 2-3 pixels around the
# whitest pixel; it agrees with the true y > 0 on 100% of 5,000 random in-frame positions) every 2nd
# frame (the paper's pixel N), binary with alpha = 0. Pixel METRA's skills fan out on this env at
# this budget (benchmarks/records/2026-12-16-pixel-learning-check.md), so FoG can be compared with it.
#
# Networks and schedule: METRA's pixel layout scaled down for a CPU (conv 8-16-32 channels, kernel 4,
# stride 2, ELU, in the actor, each Q and phi; 2 x 128 MLPs), METRA's schedule (8 trajectories of 50
# steps, then 50 gradient steps; Adam 1e-4, lambda from 30) with minibatches of 64 (METRA: 256),
# training from 2,000 transitions; 400 epochs = 160,000 env steps. One torch thread.
#   sb3-fog train configs/pixel_point_north.yaml --out runs/pixel_point_north/fog-seed0
#   sb3-fog sweep configs/sweeps/pixel_point_north.yaml         # FoG and METRA, seeds 0-2
# Profile clip_cost: the same run with CLIPScore (ViT-B-32, random weights: the arithmetic of real
# ones; no weights can be had offline) for its cost per epoch beside the stand-in, not for learning.
name: pixel_point_north
description: pixel FoG vs METRA on the point seen from above, frame score "stay on the green-blue (north) floor"
method: fog
seed: 0
env:
  id: sb3_fog/PixelPointFloor-v0
  skill_dim: 2
  score_every: 2
score:
  name: pixel_point_north_floor
  kwargs: {alpha: 0.0}
policy: MultiInputPolicy
algo_kwargs:
  learning_starts: 2000
  batch_size: 64
  buffer_size: 160000
  gradient_steps: 50
  policy_kwargs: {net_arch: [128, 128], features_extractor_kwargs: {channels: [8, 16, 32]}}
  phi_net_arch: [128, 128]
  phi_cnn_channels: [8, 16, 32]
  device: cpu
epochs: 400
checkpoint_every: 20000
eval:
  every: 40000
  n_skills: 48
  region: north
torch_threads: 1
progress_bar: false
profiles:
  clip_cost:
    epochs: 10
    eval.every: 0
    checkpoint_every: 0
    score:
      name: clip
      kwargs:
        intentions: [["The underneath plane is Green-Blue", "The underneath plane is Yellow-Orange"]]
        model_name: ViT-B-32
        pretrained: null
        mode: binary
        alpha: 0.0
        device: cpu
        precision: fp32
        batch_size: 64
