# Paper section 4.2 (figure "flip"), baseline FR-SAC: SAC rewarded with CLIP's softmax score
# (eq. softmax) on pixel Cheetah, with the paper's FR-SAC texts ("... is running normally" vs
# "... flips over", desirable first). One policy, no skills: the env is ScoreReward, not FoGWrapper;
# it is evaluated on the same 48 rollouts (its policy ignores the skill). The paper's FR-SAC is the
# FoG code with one skill, so METRA's settings throughout: METRA's CNN in every network (FRSAC's
# CnnPolicy), METRA's epoch of 8 trajectories then 200 gradient steps (pixel FoG's schedule, its 8
# envs x 200 steps here 8 episodes of one env), warm-up with the initial policy and the last step of
# a trajectory stored as terminal (FRSAC's defaults). The same env-step budget as FoG's. Before
# issue 34 this config took SB3's NatureCNN and one gradient step per env step (8x FoG's updates).
#
# Profiles (pick one: the base has no budget):
#   paper  3.2M env steps (FoG's 2,000 epochs x 1,600) on a GPU. The buffer stores each frame once
#          (optimize_memory_usage): 300,000 x 36.9 KB = 11 GB.
#   cpu    A SMOKE TEST OF THE PIPELINE, NOT A RESULT: 1,000 env steps, 4 gradient steps per 64 steps,
#          CLIP bf16 on the CPU: ~500 frames at ~2 frames/s one by one -> about 5 minutes (estimate).
name: pixel_cheetah_noflip_fr_sac
description: FR-SAC (SAC on the CLIP softmax score) on pixel Cheetah, "do not flip over" (paper section 4.2)
method: fr_sac
env:
  id: sb3_fog/PixelCheetah-v0
  score_every: 2
score:
  name: clip
  kwargs:
    intentions:
      - ["The simulated two-leg robot is running normally", "The simulated two-leg robot flips over"]
    model_name: ViT-L-14
    pretrained: openai
    mode: softmax
    device: cuda
    precision: fp32
policy: CnnPolicy
algo_kwargs:
  learning_rate: 1.0e-4
  batch_size: 256
  buffer_size: 300000
  learning_starts: 10000
  train_freq: [8, episode]  # METRA's epoch: 8 trajectories of 200 steps
  gradient_steps: 200       # METRA's (and pixel FoG's) for pixels
  optimize_memory_usage: true  # FRSAC stores the last step as terminal, which this needs
  gamma: 0.99
  tau: 0.005
  ent_coef: auto_0.01
  target_entropy: metra
  policy_kwargs: {net_arch: [1024, 1024]}
  device: cuda
eval:
  every: 160000
  n_skills: 48
checkpoint_every: 160000
profiles:
  paper:
    total_timesteps: 3200000
  cpu:
    total_timesteps: 1000
    score.kwargs.device: cpu
    score.kwargs.precision: bf16
    algo_kwargs.device: cpu
    algo_kwargs.learning_starts: 500
    algo_kwargs.batch_size: 64
    algo_kwargs.buffer_size: 10000
    algo_kwargs.train_freq: 64
    algo_kwargs.gradient_steps: 4
    algo_kwargs.policy_kwargs: {net_arch: [256, 256]}
    eval.every: 0
    eval.n_skills: 4
    eval.with_score: false
    checkpoint_every: 0
    torch_threads: 2
