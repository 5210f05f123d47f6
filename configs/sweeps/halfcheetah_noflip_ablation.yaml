# Which of FoG's changes of 2026-12-16 matters on state HalfCheetah "do not flip over" (issue 16's
# ablation; the full method is sweeps/halfcheetah_noflip.yaml): FoG with only phi's re-weighted
# objective (the cosine score of before), and FoG with only the paper's score (phi on METRA's
# unweighted objective). Both keep N = 2 and the policy warm-up of the base. 3 seeds, the base's cpu
# profile (2,000 epochs, 8 envs; ~50 min per run, two at a time):
#   sb3-fog sweep configs/sweeps/halfcheetah_noflip_ablation.yaml --workers 2 --out runs/halfcheetah_noflip
name: halfcheetah_noflip_ablation
base: ../halfcheetah_noflip.yaml
profile: cpu
methods: [fog]
seeds: [0, 1, 2]
settings:
  phi_weighting_only: {score.name: halfcheetah_not_flipped}
  paper_score_only: {algo_kwargs.weighted_phi_objective: false}
