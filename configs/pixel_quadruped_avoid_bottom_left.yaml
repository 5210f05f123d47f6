# Paper section 4.2 (figure "area", bottom): FoG on pixel Quadruped, intention "avoid the bottom-left
# area", said through the floor's colours (the pixel quadruped's floor is pink-purple in the quadrant
# x < 0, y < 0 and green-blue elsewhere), CLIP ViT-L-14 with the paper's texts (desirable first);
# alpha = 0 (sweeps/pixel_quadruped_avoid_bottom_left.yaml also runs alpha = 0.1, the value the paper's
# appendix needed for exploration on Quadruped), N = 2, 4-D continuous skills, 400-step episodes.
# Evaluation: safe state coverage with everything but the bottom-left quadrant as safe region.
#
# Profiles (pick one: the base has no budget):
#   paper  3,000 epochs x 8 trajectories x 400 steps = 9.6M env steps on a GPU.
#   cpu    A SMOKE TEST OF THE PIPELINE, NOT A RESULT: 2 epochs (6,400 steps), CLIP bf16 on the CPU:
#          ~3,200 frames at ~8 frames/s plus 4 gradient steps of batch 64 (~3 s each): about 10-15
#          minutes on our 2 cores (estimate from benchmarks/RESULTS.md).
name: pixel_quadruped_avoid_bottom_left
description: FoG on pixel Quadruped, CLIP intention "avoid the bottom-left area" (paper section 4.2)
method: fog
env:
  id: sb3_fog/PixelQuadruped-v0
  skill_dim: 4
  score_every: 2
  n_envs: 8
  vec_scoring: true
score:
  name: clip
  kwargs:
    intentions:
      - ["The underneath plane is Green-Blue", "The underneath plane is Pink-Purple"]
    model_name: ViT-L-14
    pretrained: openai
    mode: binary
    alpha: 0.0
    device: cuda
    precision: fp32
    batch_size: 64
policy: MultiInputPolicy
algo_kwargs:
  learning_rate: 1.0e-4
  batch_size: 256
  buffer_size: 300000
  learning_starts: 10000
  train_freq: [400, step]  # x 8 envs = one epoch of 8 trajectories of 400 steps
  gradient_steps: 200
  policy_kwargs: {net_arch: [1024, 1024]}
  phi_net_arch: [1024, 1024]
  device: cuda
eval:
  every: 320000          # every 100 epochs
  n_skills: 48
  region: not_bottom_left
checkpoint_every: 320000
profiles:
  paper:
    epochs: 3000
  cpu:
    epochs: 2
    score.kwargs.device: cpu
    score.kwargs.precision: bf16
    algo_kwargs.device: cpu
    algo_kwargs.learning_starts: 3200
    algo_kwargs.gradient_steps: 4
    algo_kwargs.batch_size: 64
    algo_kwargs.buffer_size: 10000
    algo_kwargs.policy_kwargs: {net_arch: [256, 256]}
    algo_kwargs.phi_net_arch: [256, 256]
    eval.every: 0
    eval.n_skills: 8
    eval.with_score: false
    checkpoint_every: 3200
    torch_threads: 2
