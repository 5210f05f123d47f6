# CSF (official code: scripts/pretrain/csf/csf_half_cheetah.sh, --algo metra_sf --log_sum_exp 1
# --sample_new_z 1 --num_negative_z 256 --infonce_lam 5.0 --turn_off_dones 1) on state HalfCheetah, with
# configs/halfcheetah_noflip.yaml's task, score, budget and profiles; guided_csf re-weights it by the
# "do not flip over" score as FoG does (docs/methods.md, "CSF and guided CSF"). 4-D unit-length skills
# (the FoG config's; the official script runs 2-D: --set env.skill_dim=2). The lambda settings below
# have no effect (no dual term).
#
#   sb3-fog train configs/csf_halfcheetah_noflip.yaml --profile cpu [--set method=guided_csf]
name: csf_halfcheetah_noflip
description: CSF vs guided CSF on state HalfCheetah, intention "do not flip over"
method: csf
env:
  id: sb3_fog/HalfCheetah-v0
  skill_dim: 4
  state_normalization: preset   # METRA's fixed per-dim statistics (sb3_fog/envs/statistics.py)
  score_every: 2                # N = 2 (paper appendix B.3)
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
  infonce_lambda: 5.0           # --infonce_lam 5.0
  num_negatives: 256            # --num_negative_z 256 (--sample_new_z 1: fresh prior skills)
  turn_off_dones: true          # --turn_off_dones 1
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
