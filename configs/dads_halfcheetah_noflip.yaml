# DADS (the METRA code's --algo dads --inner 0 --unit_length 0 --dual_reg 0) on state HalfCheetah, with
# configs/halfcheetah_noflip.yaml's task, score, budget and profiles; guided_dads re-weights it by the
# "do not flip over" score as FoG does (docs/methods.md, "DADS and guided DADS"). 4-D N(0, I) skills
# (the FoG config's skill dimension; the METRA README's DADS runs 2-D on Ant). The lambda settings
# below have no effect (no dual term).
#
#   sb3-fog train configs/dads_halfcheetah_noflip.yaml --profile cpu [--set method=guided_dads]
name: dads_halfcheetah_noflip
description: DADS vs guided DADS on state HalfCheetah, intention "do not flip over"
method: dads
env:
  id: sb3_fog/HalfCheetah-v0
  skill_dim: 4
  state_normalization: preset   # METRA's fixed per-dim statistics (sb3_fog/envs/statistics.py)
  score_every: 2                # N = 2 (paper appendix B.3)
  unit_length: false            # N(0, I) skills, as the METRA code's DADS (--unit_length 0)
score:
  name: halfcheetah_front_tip_upright
  kwargs: {alpha: 0.0}
policy: MlpPolicy
algo_kwargs:
  learning_rate: 1.0e-4
  batch_size: 256
  buffer_size: 1000000
  learning_starts: 10000
  train_freq: [8, episode]
  gradient_steps: 50
  gamma: 0.99
  tau: 0.005
  ent_coef: auto_0.01
  target_entropy: metra
  initial_lambda: 30.0
  dual_slack: 0.001
  num_alt_samples: 100          # L prior skills in the reward's marginal (--num_alt_samples)
  policy_kwargs: {net_arch: [1024, 1024]}
  phi_net_arch: [1024, 1024]
eval:
  every: 160000          # every 100 epochs
  n_skills: 48
checkpoint_every: 160000
profiles:
  paper:
    epochs: 9000
    eval.every: 800000
    checkpoint_every: 800000
  cpu:
    epochs: 2000
    algo_kwargs.policy_kwargs: {net_arch: [256, 256]}
    algo_kwargs.phi_net_arch: [256, 256]
    env.n_envs: 8
    algo_kwargs.train_freq: [200, step]
