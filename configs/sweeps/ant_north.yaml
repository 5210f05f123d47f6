# FoG vs METRA on state Ant, "stay in the north part", 3 seeds (paper section 4.1, figure "state_exp").
# Time: 6 runs of the base's profile (cpu: 28-32 min each, two at a time on our 2 cores: 1 h 32 min
# measured for the sweep, benchmarks/RESULTS.md).
#   sb3-fog sweep configs/sweeps/ant_north.yaml --profile cpu --workers 2 --out runs/ant_north
name: ant_north
base: ../ant_north.yaml
profile: cpu
methods: [fog, metra]
seeds: [0, 1, 2]
