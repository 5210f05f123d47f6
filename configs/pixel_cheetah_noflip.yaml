# Paper section 4.2 (figure "flip"): FoG on pixel Cheetah, intention "do not flip over", scored by
# CLIP ViT-L-14 (OpenAI weights) on 64x64 frames with the paper's texts (appendix "Pixel-based
# Tasks", here desirable first); alpha = 0; a frame scored every N = 2 steps (paper's default);
# 4-D continuous skills; METRA's pixel settings (200 gradient steps per epoch, buffer 300,000).
# Baselines: sweeps/pixel_cheetah_noflip.yaml (FoG, METRA, LSD; 3 seeds) and
# pixel_cheetah_noflip_fr_sac.yaml. Ablations on this task: sweeps/ablation_*.yaml.
#
# CLIP weights: open_clip downloads them on first use; offline, see docs/scores.md ("CLIP on frames").
#
# Profiles (pick one: the base has no budget):
#   paper  2,000 epochs x 8 trajectories x 200 steps = 3.2M env steps on a GPU (device cuda); the
#          paper's runs took under 24 h each on A100/H100.
#   cpu    A SMOKE TEST OF THE PIPELINE, NOT A RESULT: 2 epochs (3,200 steps), 4 gradient steps of
#          batch 64, 2 x 256 networks, CLIP in bf16 on the CPU. Estimate for our 2 cores: ViT-L-14 is
#          ~12x ViT-B-32's compute (~8 frames/s batched in bf16, RESULTS.md) -> ~200 s of scoring per
#          epoch, one pixel gradient step of batch 256 takes ~11 s here (RESULTS.md) -> ~3 s at batch 64:
#          about 10 minutes in all. Pixel learning on this CPU is out of reach (2,000 epochs ~ 53 days).
#
#   sb3-fog train configs/pixel_cheetah_noflip.yaml --profile paper
name: pixel_cheetah_noflip
description: FoG on pixel Cheetah, CLIP intention "do not flip over" (paper section 4.2)
method: fog
env:
  id: sb3_fog/PixelCheetah-v0
  skill_dim: 4
  score_every: 2
  n_envs: 8              # METRA's 8 trajectories of an epoch, collected side by side
  vec_scoring: true      # the 8 frames of a step go through CLIP in one batch
score:
  name: clip
  kwargs:
    intentions:
      - ["The simulated two-leg robot stands normally", "The simulated two-leg robot flips over"]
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
  train_freq: [200, step]  # x 8 envs = one epoch of 8 trajectories
  gradient_steps: 200
  gamma: 0.99
  tau: 0.005
  ent_coef: auto_0.01
  target_entropy: metra
  policy_kwargs: {net_arch: [1024, 1024]}
  phi_net_arch: [1024, 1024]
  device: cuda
eval:
  every: 160000          # every 100 epochs
  n_skills: 48
checkpoint_every: 160000  # each checkpoint writes the ~11 GB replay buffer; only the last is kept
profiles:
  paper:
    epochs: 2000
  cpu:
    epochs: 2
    score.kwargs.device: cpu
    score.kwargs.precision: bf16
    algo_kwargs.device: cpu
    algo_kwargs.learning_starts: 1600
    algo_kwargs.gradient_steps: 4
    algo_kwargs.batch_size: 64
    algo_kwargs.buffer_size: 10000
    algo_kwargs.policy_kwargs: {net_arch: [256, 256]}
    algo_kwargs.phi_net_arch: [256, 256]
    eval.every: 0
    eval.n_skills: 8
    eval.with_score: false
    checkpoint_every: 1600
    torch_threads: 2       # for the CNN batches, as the pixel timings ran (docs/methods.md, "Where the configs' settings come from")
