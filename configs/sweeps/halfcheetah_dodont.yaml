# DoDont and DoDont+ on state HalfCheetah "do not flip over", the two methods of the paper's Figure 4
# comparison that need demonstrations (the other five: halfcheetah_baselines.yaml). DoDont's
# instruction network classifies camera frames, so the policy runs on sb3_fog/HalfCheetahFrames-v0
# (HalfCheetah-v0's state and step, frames in info["frames"]) and the network scores the frames.
#
# First the networks (docs/experiments.md, "DoDont on HalfCheetah"; ~2.5 min to record, ~5 min per
# network on our 2-core CPU; 16.7 MB each, so they are not committed). Demonstrations: 4 "do"
# videos of the seed-0 FoG model that stay upright, 4 "don't" videos of the seed-0 METRA model that
# flip (halfcheetah_noflip sweep); DoDont+ relabels their frame pairs by the "not flipped" state
# score stored at recording (CLIP's stand-in: no CLIP weights here). Batch 256 instead of DoDont's
# 1024 (a CPU step at 1024 took ~5 s): both networks reached the 97% target (DoDont 97.6% after 250
# steps; DoDont+ 97.8% after 100 steps, relabelling agreement 95.6%, 70 "don't" pairs moved to "do").
#   python -m sb3_fog.dodont record --model runs/halfcheetah_noflip/default-fog-seed0/model.zip \
#       --env sb3_fog/HalfCheetahFrames-v0 --frames-key frames --episodes 4 --state-normalization preset \
#       --keep desirable --keep-score halfcheetah_not_flipped --out runs/dodont/do.npz
#   python -m sb3_fog.dodont record --model runs/halfcheetah_noflip/default-metra-seed0/model.zip \
#       --env sb3_fog/HalfCheetahFrames-v0 --frames-key frames --episodes 4 --state-normalization preset \
#       --keep undesirable --keep-score halfcheetah_not_flipped --out runs/dodont/dont.npz
#   python -m sb3_fog.dodont train --do runs/dodont/do.npz --dont runs/dodont/dont.npz --batch-size 256 \
#       --out runs/dodont/instruction.pt
#   python -m sb3_fog.dodont train --do runs/dodont/do.npz --dont runs/dodont/dont.npz --batch-size 256 \
#       --relabel-recorded --out runs/dodont/instruction_plus.pt
#
# Then the sweep (paths are relative to the working directory: run it from the repository root):
#   sb3-fog sweep configs/sweeps/halfcheetah_dodont.yaml --set epochs=1000 --workers 2 --out runs/halfcheetah_noflip
# Rendering a frame and the network's forward pass at every step make a DoDont step ~4x a METRA
# step here, so the 8 trajectories of an epoch run in 8 envs and the network scores their 8 frames
# in one batch (VecStateScoring): the same schedule as the 1-env runs (200 steps of each env, then
# 50 gradient steps), 1.7x faster than 1 env in a 10-epoch timing (54 s vs 90 s, two Ant runs on
# the cores), so ~1.5 hours per run at 1,000 epochs, two at a time: ~4.5 hours for the 6 runs.
name: halfcheetah_dodont
base: ../halfcheetah_noflip.yaml
profile: cpu
seeds: [0, 1, 2]
overrides:
  env.id: sb3_fog/HalfCheetahFrames-v0
  env.score_key: frames
  env.n_envs: 8
  env.vec_scoring: true
  algo_kwargs.train_freq: [200, step]
methods:
  dodont: {score: {name: dodont_instruction, kwargs: {path: runs/dodont/instruction.pt}}}
  dodont_plus: {score: {name: dodont_instruction, kwargs: {path: runs/dodont/instruction_plus.pt}}}
