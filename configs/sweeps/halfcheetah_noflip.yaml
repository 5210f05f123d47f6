# FoG vs METRA on state HalfCheetah, "do not flip over", 3 seeds (paper section 4.1, figure "state_exp").
# Time: 6 runs of the base's profile (cpu at 1,000 epochs: 42 min each, two at a time on our 2 cores: 2 h 5 min;
# the results in benchmarks/RESULTS.md come from `--set epochs=1000`).
#   sb3-fog sweep configs/sweeps/halfcheetah_noflip.yaml --profile cpu --set epochs=1000 --workers 2
#   sb3-fog report runs/halfcheetah_noflip
name: halfcheetah_noflip
base: ../halfcheetah_noflip.yaml
profile: cpu
methods: [fog, metra]
seeds: [0, 1, 2]
