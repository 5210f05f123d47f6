# Does a change to the training code change what METRA learns? METRA on state HalfCheetah as the base's
# cpu profile runs it (2 x 256, 8 envs, 4-D skills, preset normalisation, METRA's schedule), 250 epochs,
# 48 evaluation skills every 50 epochs. Run it once on each checkout, into two folders, and set the two
# reports side by side (one report per folder: the two checkouts' runs have the same config and seeds):
#   sb3-fog sweep configs/sweeps/speedup_learning_check.yaml --workers 2 --out runs/check_after
#   PYTHONPATH=/path/to/old/checkout python -m sb3_fog sweep configs/sweeps/speedup_learning_check.yaml --workers 2 --out runs/check_before
#   sb3-fog report runs/check_after; sb3-fog report runs/check_before
# The 1,000-epoch check is this sweep with --seeds 0 --set epochs=1000. The runs of 2026-12-16 used a
# script (benchmarks/results/speedup_learning_check/README.md): same setting, not the same code path.
# Time: ~7 min per run at 250 epochs, two at a time on 2 cores.
name: speedup_learning_check
base: ../halfcheetah_noflip.yaml
profile: cpu
methods: [metra]
seeds: [0, 1]
overrides:
  epochs: 250
  eval.every: 80000
  checkpoint_every: 80000
