# FoG on pixel Franka Kitchen with three intentions (paper appendix "Results on Franka Kitchen"),
# 3 seeds; undesirable texts are ours (the paper gives the desirable ones only). GPU: --profile paper.
name: kitchen_intentions
base: ../pixel_kitchen_intentions.yaml
profile: cpu
methods: [fog]
seeds: [0, 1, 2]
settings:
  stretched:
    score.kwargs.intentions: [["robotic arm is stretched", "robotic arm is folded"]]
  twisted:
    score.kwargs.intentions: [["robotic arm is twisted", "robotic arm is straight"]]
  on_the_right:
    score.kwargs.intentions: [["robotic arm is on the right of the scene", "robotic arm is on the left of the scene"]]
