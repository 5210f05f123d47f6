# FoG (alpha 0 and 0.1) vs METRA on pixel Quadruped, "avoid the bottom-left area", 3 seeds (paper
# section 4.2, figure "area"; alpha 0.1: the appendix "Quadruped learns to not flip" found that
# alpha = 0 can stop the quadruped from exploring). METRA ignores alpha: it runs once per seed.
# GPU: --profile paper (9 runs of 3,000 epochs).
name: pixel_quadruped_avoid_bottom_left
base: ../pixel_quadruped_avoid_bottom_left.yaml
profile: cpu
methods: [fog, metra]
seeds: [0, 1, 2]
settings:
  alpha0: {score.kwargs.alpha: 0.0}
  alpha0.1: {score.kwargs.alpha: 0.1}
exclude:
  - {setting: alpha0.1, method: metra}
