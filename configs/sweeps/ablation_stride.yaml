# Ablation of the scoring stride N on pixel Cheetah "do not flip over" (paper section 4.3, figure
# "ablation", middle): a frame scored every N = 1, 10, 20 steps, the score held in between. 3 seeds.
name: ablation_stride
base: ../pixel_cheetah_noflip.yaml
profile: cpu
methods: [fog]
seeds: [0, 1, 2]
settings:
  N1: {env.score_every: 1}
  N10: {env.score_every: 10}
  N20: {env.score_every: 20}
