# Two intentions at once (AND, eq. multi_fs) on pixel Cheetah (paper appendix "Results on Multiple
# Intentions"): "do not flip over" AND "avoid the right area", with the paper's texts for that
# experiment (desirable first), against the single "do not flip" intention. 3 seeds. Evaluation:
# flips, and safe state coverage with the left (x < 0) as safe region.
name: ablation_two_intentions
base: ../pixel_cheetah_noflip.yaml
profile: cpu
methods: [fog]
seeds: [0, 1, 2]
overrides:
  eval.region: west
settings:
  one_intention: {}
  two_intentions:
    score.kwargs.intentions:
      - ["agent stands normally", "agent flips over"]
      - ["ground is Green-Blue", "ground is Yellow-Orange"]
