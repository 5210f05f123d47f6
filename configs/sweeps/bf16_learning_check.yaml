# bf16's learning check at the paper's width: METRA on state HalfCheetah as speedup_learning_check.yaml
# runs it, but with 2 x 1024 policy, critics and phi, in fp32 and with bf16 matmuls (the actor's hidden
# layers and the Qs under bf16 autocast; needs a CPU with bf16 instructions or a GPU). One seed.
#   sb3-fog sweep configs/sweeps/bf16_learning_check.yaml --workers 1 --out runs/bf16_learning_check
#   sb3-fog report runs/bf16_learning_check
# The run of 2026-12-21 used a script (benchmarks/results/bf16_learning_check/README.md): same setting,
# not the same code path. Time: 20.0 min (bf16), 36.7 min (fp32, a third process on the cores) on our 2-core Xeon.
name: bf16_learning_check
base: ../halfcheetah_noflip.yaml
profile: cpu
methods: [metra]
seeds: [0]
overrides:
  epochs: 250
  eval.every: 80000
  checkpoint_every: 80000
  algo_kwargs.phi_net_arch: [1024, 1024]
settings:
  fp32: {algo_kwargs.policy_kwargs: {net_arch: [1024, 1024]}}
  bf16: {algo_kwargs.policy_kwargs: {net_arch: [1024, 1024], bf16_matmuls: true}}
