# CSF as its official scripts/pretrain/csf/csf_ant.sh runs it (2-D unit-length skills, --algo metra_sf
# --log_sum_exp 1 --sample_new_z 1 --num_negative_z 256 --infonce_lam 5.0 --turn_off_dones 1) with
# configs/ant_north.yaml's task, score, budget and profiles; guided_csf re-weights it by the "stay
# north" score as FoG does (docs/methods.md, "CSF and guided CSF"). The lambda settings below have no
# effect (no dual term).
#
#   sb3-fog train configs/csf_ant_north.yaml --profile cpu [--set method=guided_csf]
name: csf_ant_north
description: CSF vs guided CSF on state Ant, intention "stay in the north part"
method: csf
env:
  id: sb3_fog/Ant-v0
  skill_dim: 2
  state_normalization: preset   # METRA's fixed per-dim statistics (sb3_fog/envs/statistics.py)
  score_every: 2                # N = 2 (paper appendix B.3)
score:
  name: ant_north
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
  every: 160000
  n_skills: 48
  region: north
checkpoint_every: 160000
profiles:
  paper:
    epochs: 9000
    eval.every: 800000
    checkpoint_every: 800000
  cpu:
    epochs: 1000
    algo_kwargs.policy_kwargs: {net_arch: [256, 256]}
    algo_kwargs.phi_net_arch: [256, 256]
    # METRA's 8 trajectories of an epoch stepped in 8 envs (200 steps each, then 50 gradient
    # steps: the same schedule as 1 env, 1.4-1.9x faster here, benchmarks/parallel_envs.py)
    env.n_envs: 8
    algo_kwargs.train_freq: [200, step]
