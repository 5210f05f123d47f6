# Robustness to score noise on state HalfCheetah "do not flip over" (the paper runs it on pixel
# Cheetah with CLIP, section 4.3): the base's binary score (the paper's halfcheetah_front_tip_upright)
# flipped 1 <-> alpha with probability b = 0, 0.1, 0.3, 0.5 (NoisyScore, seeded with the run's seed);
# until issue 34 the noisy settings wrapped the cosine score halfcheetah_not_flipped, the pre-faithful
# FoG's, while b = 0 had become the paper's: the committed noise runs wrapped the cosine one. 3 seeds at the cpu profile with
# 1,000 epochs (~40 min per run, two at a time).
# b = 0 is the base config itself, so its setting is named "default": pointed at the folder of
# sweeps/halfcheetah_noflip.yaml, the sweep reuses those three FoG runs and trains the 9 others
# (~3 hours); the "default" FoG row of the report is b = 0.
#   sb3-fog sweep configs/sweeps/halfcheetah_ablation_noise.yaml --set epochs=1000 --workers 2 --out runs/halfcheetah_noflip
# The runs in benchmarks/RESULTS.md stepped each epoch's 8 trajectories in 8 envs (the same schedule,
# ~22 min per run here), as the base's cpu profile now does. Since 2026-12-16 the base is FoG as the
# paper has it (paper score, N = 2, re-weighted phi objective, policy warm-up): the committed results
# ran the earlier base (cosine score, N = 1, phi unweighted; their config.yaml files say so).
name: halfcheetah_ablation_noise
base: ../halfcheetah_noflip.yaml
profile: cpu
methods: [fog]
seeds: [0, 1, 2]
settings:
  default: {}  # b = 0: the base
  b0.1:
    score: {name: noisy, kwargs: {flip_probability: 0.1, score: {name: halfcheetah_front_tip_upright, kwargs: {alpha: 0.0}}}}
  b0.3:
    score: {name: noisy, kwargs: {flip_probability: 0.3, score: {name: halfcheetah_front_tip_upright, kwargs: {alpha: 0.0}}}}
  b0.5:
    score: {name: noisy, kwargs: {flip_probability: 0.5, score: {name: halfcheetah_front_tip_upright, kwargs: {alpha: 0.0}}}}
