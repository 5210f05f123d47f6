# Paper section 4.1 (figure "state_exp", right): FoG on state-based Ant with the intention "stay in
# the north part of the plane" (y > 0); METRA is the baseline (sweeps/ant_north.yaml, 3 seeds).
# Score: the paper's LLM-written function as a ready score (y > 0), scored every N = 2 states with
# alpha = 0 (appendix B.3); phi on the re-weighted objective and the warm-up with the initial policy
# (FoG's defaults); 2-D continuous skills; METRA's hyperparameters. Evaluation: region share (of
# cells), region state share (of states) and safe state coverage of the north.
#
# Profiles (pick one: the base has no budget):
#   paper  9,000 epochs x 8 trajectories x 200 steps = 14.4M env steps, 2 x 1024 networks; a day or
#          more on our 2-core CPU (~10x slower networks than the cpu profile's): use a GPU.
#   cpu    1,000 epochs = 1.6M env steps at 2 x 256, the 8 trajectories of an epoch in 8 envs.
#          Measured (benchmarks/RESULTS.md, 3 seeds): 28-32 min per run with two runs side by side on
#          our 2 cores (1 env: ~62 min). FoG keeps 84-93% of its coverage in the north, METRA 40-46%.
#
#   sb3-fog train configs/ant_north.yaml --profile cpu [--set method=metra]
name: ant_north
description: FoG vs METRA on state Ant, intention "stay in the north part" (paper section 4.1)
method: fog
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
