# FoG vs METRA on state Ant, "stay in the north part", 3 seeds (paper section 4.1, figure "state_exp").
# Time: 6 runs of the base's profile (cpu: ~55 min each, measured at 500 epochs; two at a time on our 2 cores:
# ~3 hours).
name: ant_north
base: ../ant_north.yaml
profile: cpu
methods: [fog, metra]
seeds: [0, 1, 2]
