# Robustness to score noise on pixel Cheetah "do not flip over" (paper section 4.3, figure
# "ablation", right): CLIP's binary score flipped with probability b = 0, 0.1, 0.3, 0.5 (NoisyScore;
# the flips are seeded with the run's seed). 3 seeds.
name: ablation_noise
base: ../pixel_cheetah_noflip.yaml
profile: cpu
methods: [fog]
seeds: [0, 1, 2]
settings:
  b0: {}
  b0.1:
    score:
      name: noisy
      kwargs:
        flip_probability: 0.1
        score: &clip
          name: clip
          kwargs:
            intentions: [["The simulated two-leg robot stands normally", "The simulated two-leg robot flips over"]]
            model_name: ViT-L-14
            pretrained: openai
            mode: binary
            alpha: 0.0
            device: cuda
            precision: fp32
            batch_size: 64
  b0.3: {score: {name: noisy, kwargs: {flip_probability: 0.3, score: *clip}}}
  b0.5: {score: {name: noisy, kwargs: {flip_probability: 0.5, score: *clip}}}
