# FoG vs METRA on pixel_humanoid_twisted, 3 seeds (paper section 4.2, figure "humanoid"). GPU: --profile paper.
name: pixel_humanoid_twisted
base: ../pixel_humanoid_twisted.yaml
profile: cpu
methods: [fog, metra]
seeds: [0, 1, 2]
