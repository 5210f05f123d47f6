# The mirror of halfcheetah_frames_avoid_right.yaml: FoG told to avoid the *left* area (score
# `pixel_cheetah_right_floor`: yellow-orange floor -> 1, green-blue -> alpha = 0.1, read from camera frames
# only; state policy and phi). Not in the paper: at our budgets METRA's HalfCheetah skills run
# backwards, to the left, by themselves (73% and 90% of its cells west of the start at 500 epochs), so
# "avoid the right" is nearly free there and "avoid the left" is the intention that tests whether
# the frame score steers the skills. The METRA baseline is the avoid-right sweep's METRA (its
# training ignores the score); its share of cells in the east is 1 - its share in the west.
# alpha = 0.1, not 0: the stand-in's floor turns yellow only at x ~ 4.5, so the cheetah starts on
# the undesirable side, and with alpha = 0 every reward near the start is 0 (a first try with alpha = 0
# had not moved, 2 cells, mean score 0, when stopped at epoch 200: this sweep with
# --set score.kwargs.alpha=0.0); 0.1 keeps a tenth of METRA's
# signal there, as in the paper's Quadruped no-flip ablation, where alpha = 0 stayed near the start
# and alpha = 0.1 explored (appendix).
#   sb3-fog sweep configs/sweeps/halfcheetah_frames_avoid_left.yaml --set epochs=500 --workers 2 --out runs/hc_avoid_left
# The graded score (the stand-in's softmax mode, temperature 0.1; alpha is then unused): 0.04 just left
# of the start, 0.25 in [0, 5], 0.80 in [5, 10] (docs/scores.md), so the reward already grows a little
# to the right of the start:
#   sb3-fog sweep configs/sweeps/halfcheetah_frames_avoid_left.yaml --set epochs=500 --set score.kwargs.mode=softmax \
#       --workers 2 --out runs/hc_avoid_left_softmax
name: halfcheetah_frames_avoid_left
base: ../halfcheetah_noflip.yaml
profile: cpu
methods: [fog]
seeds: [0, 1, 2]
overrides:
  description: FoG on HalfCheetah with a frame score, intention "avoid the left area" (mirror of paper section 4.2)
  env.id: sb3_fog/HalfCheetahFrames-v0
  env.score_key: frames
  env.score_every: 2
  env.n_envs: 8
  env.vec_scoring: true
  algo_kwargs.train_freq: [200, step]
  score: {name: pixel_cheetah_right_floor, kwargs: {alpha: 0.1}}
  eval.region: east
