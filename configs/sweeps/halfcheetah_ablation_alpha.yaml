# The alpha ablation on state HalfCheetah "do not flip over" (the paper runs it on pixel Cheetah with
# CLIP, section 4.3; here the state score halfcheetah_not_flipped, whose undesirable states score
# alpha instead of 0): alpha = 0, 0.5, 0.8. The softmax setting needs an image-text score and is in
# ablation_alpha.yaml (pixels). 3 seeds, the base's cpu profile with the budget of the METRA-vs-FoG
# runs (1,000 epochs; ~45 min per run on our 2 cores, two at a time: ~4.5 hours for the 9 runs).
#   sb3-fog sweep configs/sweeps/halfcheetah_ablation_alpha.yaml --set epochs=1000 --workers 2
name: halfcheetah_ablation_alpha
base: ../halfcheetah_noflip.yaml
profile: cpu
methods: [fog]
seeds: [0, 1, 2]
settings:
  alpha0: {score.kwargs.alpha: 0.0}
  alpha0.5: {score.kwargs.alpha: 0.5}
  alpha0.8: {score.kwargs.alpha: 0.8}
