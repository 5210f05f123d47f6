# Paper section 4.2 (figure "humanoid", right): FoG on the Puppet (the Humanoid held upright by a string
# from an anchor above its head that moves with it), intention "running postures", CLIP ViT-L-14.
# THE PAPER DOES NOT LIST ITS PUPPET TEXTS: the pair below is ours (the paper says METRA's puppet
# "wriggles with squat postures" and FoG shows "running" ones). alpha = 0, N = 2, 2-D continuous
# skills (as Humanoid), 400-step episodes. Baseline: sweeps/pixel_puppet_running.yaml (FoG, METRA).
#
# Profiles (pick one: the base has no budget):
#   paper  4,000 epochs x 8 x 400 steps = 12.8M env steps on a GPU (the paper's table has no
#          Puppet column: Humanoid's budget, an assumption).
#   cpu    A SMOKE TEST OF THE PIPELINE, NOT A RESULT: 2 epochs (6,400 steps; the humanoid's physics
#          and frames run at ~380 steps/s here), CLIP bf16 on the CPU (~3,200 frames at ~8 frames/s),
#          4 gradient steps of batch 64: about 15 minutes on our 2 cores (estimate from RESULTS.md).
name: pixel_puppet_running
description: FoG on the pixel Puppet, CLIP intention "running postures" (paper section 4.2; texts ours)
method: fog
env:
  id: sb3_fog/PixelPuppet-v0
  skill_dim: 2
  score_every: 2
  n_envs: 8
  vec_scoring: true
score:
  name: clip
  kwargs:
    intentions:
      - ["The simulated humanoid robot is running", "The simulated humanoid robot is squatting"]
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
  train_freq: [400, step]
  gradient_steps: 200
  policy_kwargs: {net_arch: [1024, 1024]}
  phi_net_arch: [1024, 1024]
  device: cuda
eval:
  every: 320000
  n_skills: 48
  video_every: 1280000    # a video of 4 skills every 400 epochs: the postures are the result
checkpoint_every: 320000
profiles:
  paper:
    epochs: 4000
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
    eval.video_every: 0
    checkpoint_every: 3200
    torch_threads: 2
