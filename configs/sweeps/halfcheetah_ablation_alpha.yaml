# The alpha ablation on state HalfCheetah "do not flip over" (the paper runs it on pixel Cheetah with
# CLIP, section 4.3; here the state score halfcheetah_not_flipped, whose undesirable states score
# alpha instead of 0): alpha = 0, 0.5, 0.8. The softmax setting needs an image-text score and is in
# ablation_alpha.yaml (pixels). 3 seeds, the base's cpu profile with the budget of the METRA-vs-FoG
# runs (1,000 epochs; ~40 min per run on our 2 cores, two at a time).
# alpha = 0 is the base config itself, so its setting is named "default": pointed at the folder of
# sweeps/halfcheetah_noflip.yaml, the sweep reuses those three FoG runs and trains the 6 others
# (~2 hours), and one report covers the whole HalfCheetah study (the "default" FoG row is alpha 0).
#   sb3-fog sweep configs/sweeps/halfcheetah_ablation_alpha.yaml --set epochs=1000 --workers 2 --out runs/halfcheetah_noflip
# The runs in benchmarks/RESULTS.md stepped each epoch's 8 trajectories in 8 envs (the same schedule,
# ~22 min per run here), as the base's cpu profile now does. Since 2026-12-16 the base is FoG as the
# paper has it (paper score, N = 2, re-weighted phi objective, policy warm-up): the committed results
# ran the earlier base (cosine score, N = 1, phi unweighted; their config.yaml files say so).
name: halfcheetah_ablation_alpha
base: ../halfcheetah_noflip.yaml
profile: cpu
methods: [fog]
seeds: [0, 1, 2]
settings:
  default: {}  # alpha 0: the base
  alpha0.5: {score.kwargs.alpha: 0.5}
  alpha0.8: {score.kwargs.alpha: 0.8}
