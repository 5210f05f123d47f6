# Paper appendix "Results on Franka Kitchen" (figure "kitchen"): FoG on pixel Franka Kitchen with
# three intentions, one run each: the arm "is stretched" (this file's default), "is twisted", "is on
# the right of the scene" (sweeps/kitchen_intentions.yaml runs all three). CLIP ViT-L-14.
# THE PAPER GIVES ONLY THE DESIRABLE TEXTS: the undesirable ones below are ours. The paper gives no
# Kitchen budget or skill space either: METRA's Kitchen settings are used (24 discrete skills,
# 50-step episodes, buffer 100,000; docs/methods.md, "Where the configs' settings come from") and
# 2,000 epochs, an assumption.
# alpha = 0, N = 2. Evaluation: task coverage (how many of the 7 tasks any skill achieves) and the
# end effector's x-y trajectories (skills.png).
#
# Profiles (pick one: the base has no budget):
#   paper  2,000 epochs x 8 trajectories x 50 steps = 800,000 env steps on a GPU (an assumption, above).
#   cpu    A SMOKE TEST OF THE PIPELINE, NOT A RESULT: 4 epochs (1,600 steps), CLIP bf16 on the CPU
#          (~800 frames at ~8 frames/s), 4 gradient steps of batch 64: about 5 minutes on our 2 cores
#          (estimate; Kitchen's physics and frames are not benchmarked in RESULTS.md).
name: pixel_kitchen_intentions
description: FoG on pixel Franka Kitchen, CLIP intention "the arm is stretched" (paper appendix; undesirable texts ours)
method: fog
env:
  id: sb3_fog/PixelKitchen-v0
  skill_dim: 24
  discrete: true
  score_every: 2
  n_envs: 8
  vec_scoring: true
score:
  name: clip
  kwargs:
    intentions:
      - ["robotic arm is stretched", "robotic arm is folded"]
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
  buffer_size: 100000
  learning_starts: 10000
  train_freq: [50, step]   # x 8 envs = one epoch of 8 trajectories of 50 steps
  gradient_steps: 200
  policy_kwargs: {net_arch: [1024, 1024]}
  phi_net_arch: [1024, 1024]
  device: cuda
eval:
  every: 40000           # every 100 epochs
  n_skills: 48
checkpoint_every: 40000
profiles:
  paper:
    epochs: 2000
  cpu:
    epochs: 4
    score.kwargs.device: cpu
    score.kwargs.precision: bf16
    algo_kwargs.device: cpu
    algo_kwargs.learning_starts: 800
    algo_kwargs.gradient_steps: 4
    algo_kwargs.batch_size: 64
    algo_kwargs.buffer_size: 10000
    algo_kwargs.policy_kwargs: {net_arch: [256, 256]}
    algo_kwargs.phi_net_arch: [256, 256]
    eval.every: 0
    eval.n_skills: 24
    eval.with_score: false
    checkpoint_every: 800
    torch_threads: 2
