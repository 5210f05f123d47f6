# FoG vs METRA on pixel_puppet_running, 3 seeds (paper section 4.2, figure "humanoid"). GPU: --profile paper.
name: pixel_puppet_running
base: ../pixel_puppet_running.yaml
profile: cpu
methods: [fog, metra]
seeds: [0, 1, 2]
