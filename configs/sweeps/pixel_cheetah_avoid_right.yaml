# FoG vs METRA and LSD on pixel_cheetah_avoid_right, 3 seeds (paper section 4.2; FR-SAC: ../pixel_cheetah_noflip_fr_sac.yaml).
# The pixel experiments need a GPU: run with --profile paper (2,000 epochs each); the cpu profile is a smoke test.
#   sb3-fog sweep configs/sweeps/pixel_cheetah_avoid_right.yaml --profile paper --executor ray --ray-address auto
name: pixel_cheetah_avoid_right
base: ../pixel_cheetah_avoid_right.yaml
profile: cpu
methods: [fog, metra, lsd]
seeds: [0, 1, 2]
