# Paper section 4.2 (figure "area", top): FoG on pixel Cheetah, intention "avoid the right area",
# said through the floor's colours (the pixel cheetah's floor is green-blue on the left and
# yellow-orange on the right), CLIP ViT-L-14 with the paper's texts (desirable first); alpha = 0,
# N = 2, 4-D continuous skills. Evaluation: safe state coverage with the left (x < 0) as safe region.
# Baselines: sweeps/pixel_cheetah_avoid_right.yaml (FoG, METRA, LSD; 3 seeds).
#
# Profiles (pick one: the base has no budget):
#   paper  2,000 epochs x 8 x 200 steps = 3.2M env steps on a GPU.
#   cpu    A SMOKE TEST OF THE PIPELINE, NOT A RESULT: 2 epochs with the documented stand-in for CLIP
#          (no CLIP weights can be had offline): `pixel_cheetah_left_floor`, which reads only the frame
#          (the floor colour in its bottom rows: green-blue -> 1, yellow-orange -> 0; it agrees with the
#          true x < 0 on 94.5% of frames, turning at x ~ 4.5, benchmarks/RESULTS.md). Pixel learning
#          needs a GPU: one CPU epoch of METRA's CNNs takes ~38 minutes here.
name: pixel_cheetah_avoid_right
description: FoG on pixel Cheetah, CLIP intention "avoid the right area" (paper section 4.2)
method: fog
env:
  id: sb3_fog/PixelCheetah-v0
  skill_dim: 4
  score_every: 2
  n_envs: 8
  vec_scoring: true
score:
  name: clip
  kwargs:
    intentions:
      - ["The underneath plane is Green-Blue", "The underneath plane is Yellow-Orange"]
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
  train_freq: [200, step]
  gradient_steps: 200
  policy_kwargs: {net_arch: [1024, 1024]}
  phi_net_arch: [1024, 1024]
  device: cuda
eval:
  every: 160000
  n_skills: 48
  region: west
checkpoint_every: 160000
profiles:
  paper:
    epochs: 2000
  cpu:
    epochs: 2
    score: {name: pixel_cheetah_left_floor, kwargs: {alpha: 0.0}}
    algo_kwargs.device: cpu
    algo_kwargs.learning_starts: 1600
    algo_kwargs.gradient_steps: 4
    algo_kwargs.batch_size: 64
    algo_kwargs.buffer_size: 10000
    algo_kwargs.policy_kwargs: {net_arch: [256, 256]}
    algo_kwargs.phi_net_arch: [256, 256]
    eval.every: 0
    eval.n_skills: 8
    checkpoint_every: 1600
    torch_threads: 2
  cpu_small:
    # The CPU-sized pixel check: does phi spread the skills from pixels at all? NOT A REPRODUCTION.
    # 32 x 32 frames (the paper: 64 x 64) through three narrow conv layers (16-32-64 channels, 256
    # features; METRA: four, 48-96-192-384, 1536) in the actor, each Q and phi; 2 x 256 MLPs; METRA's
    # state schedule (8 x 200 steps, then 50 gradient steps of batch 256; the paper's pixel runs take
    # 200); the stand-in frame score; one torch thread. Epochs: what fits ~60 min per run here
    # (benchmarks/RESULTS.md, "Pixel skills on a CPU").
    epochs: 200
    env.kwargs: {width: 32, height: 32}
    score: {name: pixel_cheetah_left_floor, kwargs: {alpha: 0.0}}
    algo_kwargs.device: cpu
    algo_kwargs.gradient_steps: 50
    algo_kwargs.buffer_size: 100000
    algo_kwargs.policy_kwargs: {net_arch: [256, 256], features_extractor_kwargs: {channels: [16, 32, 64]}}
    algo_kwargs.phi_net_arch: [256, 256]
    algo_kwargs.phi_cnn_channels: [16, 32, 64]
    eval.every: 48000
    checkpoint_every: 48000
    torch_threads: 1
