# Ablation of alpha on pixel Cheetah "do not flip over" (paper section 4.3, figure "ablation", left):
# the binary score with alpha = 0, 0.5, 0.8, and the softmax ("sim", eq. softmax) score. 3 seeds.
# GPU: --profile paper (12 runs of 2,000 epochs).
name: ablation_alpha
base: ../pixel_cheetah_noflip.yaml
profile: cpu
methods: [fog]
seeds: [0, 1, 2]
settings:
  alpha0: {score.kwargs.alpha: 0.0}
  alpha0.5: {score.kwargs.alpha: 0.5}
  alpha0.8: {score.kwargs.alpha: 0.8}
  softmax: {score.kwargs.mode: softmax}
