# Robustness to score noise on state HalfCheetah "do not flip over" (the paper runs it on pixel
# Cheetah with CLIP, section 4.3): the binary not-flipped score flipped 1 <-> alpha with probability
# b = 0, 0.1, 0.3, 0.5 (NoisyScore, seeded with the run's seed). 3 seeds at the cpu profile with
# 1,000 epochs (~45 min per run, two at a time: ~6 hours for the 12 runs).
#   sb3-fog sweep configs/sweeps/halfcheetah_ablation_noise.yaml --set epochs=1000 --workers 2
name: halfcheetah_ablation_noise
base: ../halfcheetah_noflip.yaml
profile: cpu
methods: [fog]
seeds: [0, 1, 2]
settings:
  b0: {}
  b0.1:
    score: {name: noisy, kwargs: {flip_probability: 0.1, score: {name: halfcheetah_not_flipped, kwargs: {alpha: 0.0}}}}
  b0.3:
    score: {name: noisy, kwargs: {flip_probability: 0.3, score: {name: halfcheetah_not_flipped, kwargs: {alpha: 0.0}}}}
  b0.5:
    score: {name: noisy, kwargs: {flip_probability: 0.5, score: {name: halfcheetah_not_flipped, kwargs: {alpha: 0.0}}}}
