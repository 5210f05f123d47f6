# DoDont and DoDont+ on state HalfCheetah "do not flip over", the two methods of the paper's Figure 4
# comparison that need demonstrations (the other five: halfcheetah_baselines.yaml). DoDont's
# instruction network classifies camera frames, so the policy runs on sb3_fog/HalfCheetahFrames-v0
# (HalfCheetah-v0's state and step, frames in info["frames"]) and the network scores the frames.
#
# First the networks (docs/experiments.md, "DoDont on HalfCheetah"; ~20 s to record 48 candidate
# skills, ~5 min per network on our 2-core CPU; 16.7 MB each, so they are not committed). `--keep`
# rolls out 48 skills and keeps the clearest: "do" videos upright throughout, "don't" videos with
# the most flipped steps. The 12-14 networks: 4 "do" videos of the seed-1 METRA+ model (upright,
# running), 2 "don't" videos of the seed-0 METRA+ model (running, then flipped: 37% and 35% of their
# steps) and 2 of the seed-0 LSD model (on its back in place: 95%), from the halfcheetah_baselines
# sweep (any models with such skills do: the FoG paper took its videos from FoG agents). DoDont+
# relabels the frame pairs by the "not flipped" state score stored at recording (CLIP's stand-in:
# no CLIP weights here), each verdict kept with probability 0.7 (train --label-accuracy, the paper's
# ~70% right labels). Batch 256 instead of DoDont's 1024 (a CPU step at 1024 took ~5 s). Since issue
# 34 DoDont's phi trains on the re-weighted objective, as FoG's; the committed DoDont / DoDont+ results
# ran before that (phi unweighted: algo_kwargs.weighted_phi_objective: false; clean relabelling:
# --label-accuracy 1).
# Seeds 1 and 2 got new networks (the models above were lost): their commands and reports are in
# benchmarks/results/halfcheetah_noflip/dodont_networks_seed{1,2}.json; each run's metrics.json
# records the SHA-256 of the network it read (run.score_files; seed 2 on).
#   R="--env sb3_fog/HalfCheetahFrames-v0 --frames-key frames --keep-score halfcheetah_not_flipped"
#   sb3-fog dodont record --model runs/halfcheetah_noflip/default-metra_plus-seed1/model.zip $R \
#       --episodes 4 --keep desirable --out runs/dodont/do.npz
#   sb3-fog dodont record --model runs/halfcheetah_noflip/default-metra_plus-seed0/model.zip $R \
#       --episodes 2 --keep undesirable --out runs/dodont/dont_metra_plus.npz
#   sb3-fog dodont record --model runs/halfcheetah_noflip/default-lsd-seed0/model.zip $R \
#       --episodes 2 --keep undesirable --out runs/dodont/dont_lsd.npz
#   D="--do runs/dodont/do.npz --dont runs/dodont/dont_metra_plus.npz runs/dodont/dont_lsd.npz --batch-size 256"
#   sb3-fog dodont train $D --out runs/dodont/instruction.pt
#   sb3-fog dodont train $D --relabel-recorded --out runs/dodont/instruction_plus.pt
#
# Then the sweep (paths are relative to the working directory: run it from the repository root):
#   sb3-fog sweep configs/sweeps/halfcheetah_dodont.yaml --set epochs=1000 --workers 2 --out runs/halfcheetah_noflip
# Rendering a frame and the network's forward pass at every step make a DoDont step ~4x a METRA
# step here, so the 8 trajectories of an epoch run in 8 envs and the network scores their 8 frames
# in one batch (VecStateScoring): the same schedule as the 1-env runs (200 steps of each env, then
# 50 gradient steps), 1.7x faster than 1 env in a 10-epoch timing (54 s vs 90 s, two Ant runs on
# the cores); measured at 1,000 epochs: 111 min per run, two at a time (with a third run and a CI
# run sharing the cores part of the time): ~5.5 hours for the 6 runs. One seed: add --seeds 0.
name: halfcheetah_dodont
base: ../halfcheetah_noflip.yaml
profile: cpu
seeds: [0, 1, 2]
overrides:
  env.id: sb3_fog/HalfCheetahFrames-v0
  env.score_key: frames
  env.n_envs: 8
  env.vec_scoring: true
  env.score_every: 1  # DoDont's network weighs every transition (the base's N = 2 is FoG's)
  algo_kwargs.train_freq: [200, step]
methods:
  dodont: {score: {name: dodont_instruction, kwargs: {path: runs/dodont/instruction.pt}}}
  dodont_plus: {score: {name: dodont_instruction, kwargs: {path: runs/dodont/instruction_plus.pt}}}
