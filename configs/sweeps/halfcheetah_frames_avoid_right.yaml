# FoG vs METRA, intention "avoid the right area" (paper section 4.2, figure "area", top), as far as
# our CPUs allow: the score reads only camera frames, the policy and phi read states.
#
# The paper's run is pixel Cheetah: CNN policy and phi on 64x64 frames, CLIP scoring the frames
# (pixel_cheetah_avoid_right.yaml). One CPU epoch of those CNNs takes ~38 min here, so this sweep keeps
# the part that makes it a pixel experiment, the score, and drops the CNNs: the cheetah runs on
# sb3_fog/HalfCheetahFrames-v0 (HalfCheetah-v0's state and step, the pixel cheetah's floor and camera
# frames in info["frames"]) and FoG multiplies METRA's reward by `pixel_cheetah_left_floor`, the
# documented stand-in for CLIP (no CLIP weights here): it reads the floor colour in the bottom rows of
# the newest frame (green-blue -> 1, yellow-orange -> alpha = 0), never the state, and agrees with the
# true x < 0 on 94.5% of frames, turning at x ~ 4.5 (benchmarks/RESULTS.md). The paper scores every
# 2nd frame (N = 2). Evaluation: share of the coverage on the left (x < 0, region "west").
# The 8 trajectories of an epoch run in 8 envs, scored in one batch (VecStateScoring).
# 1,000 epochs (1.6M env steps, half the pixel run's 2,000 epochs) took 38.5 min per run, two at a time:
#   sb3-fog sweep configs/sweeps/halfcheetah_frames_avoid_right.yaml --set epochs=1000 --workers 2 --out runs/hc_avoid_right
# benchmarks/RESULTS.md has seeds 0, 1 and 2, trained to 500 epochs by the sweep (--set epochs=500; seed 2 a day later;
# at 500 epochs the skills had not yet reached the right area) and seed 0 then on to 1,000 from its last checkpoint:
#   sb3-fog train runs/hc_avoid_right/default-fog-seed0/config.yaml --set epochs=1000 --resume --out runs/hc_avoid_right/default-fog-seed0
name: halfcheetah_frames_avoid_right
base: ../halfcheetah_noflip.yaml
profile: cpu
methods: [fog, metra]
seeds: [0, 1, 2]
overrides:
  description: FoG vs METRA on HalfCheetah with a frame score, intention "avoid the right area" (paper section 4.2)
  env.id: sb3_fog/HalfCheetahFrames-v0
  env.score_key: frames
  env.score_every: 2
  env.n_envs: 8
  env.vec_scoring: true
  algo_kwargs.train_freq: [200, step]
  score: {name: pixel_cheetah_left_floor, kwargs: {alpha: 0.0}}
  eval.region: west
