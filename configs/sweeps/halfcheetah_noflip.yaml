# FoG vs METRA on state HalfCheetah, "do not flip over", 5 seeds (paper section 4.1, figure "state_exp"),
# FoG as the paper has it (the base: paper score, N = 2, re-weighted phi objective, policy warm-up).
# Time: 10 runs of the base's cpu profile (2,000 epochs, 8 envs; ~50 min per run, two at a time on our
# 2 cores: ~4.2 hours); measured minutes per run in benchmarks/RESULTS.md ("Faithful FoG").
#   sb3-fog sweep configs/sweeps/halfcheetah_noflip.yaml --workers 2 --out runs/halfcheetah_noflip
#   sb3-fog report runs/halfcheetah_noflip
name: halfcheetah_noflip
base: ../halfcheetah_noflip.yaml
profile: cpu
methods: [fog, metra]
seeds: [0, 1, 2, 3, 4]
