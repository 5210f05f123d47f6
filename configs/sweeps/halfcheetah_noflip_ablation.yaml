# Which of FoG's changes of 2026-12-16 matters on state HalfCheetah "do not flip over" (issue 16's
# ablation; the full method is sweeps/halfcheetah_noflip.yaml): FoG with only phi's re-weighted
# objective (the cosine score of before), and FoG with only the paper's score (phi on METRA's
# unweighted objective). Both keep N = 2 and the policy warm-up of the base. 3 seeds. The reported
# ablation (benchmarks/RESULTS.md, "Which change matters") ran at 1,000 epochs (~25-30 min per run,
# two at a time) and is read beside the 2,000-epoch main runs at 1.6M steps:
#   sb3-fog sweep configs/sweeps/halfcheetah_noflip_ablation.yaml --set epochs=1000 --workers 2 --out runs/halfcheetah_noflip
#   sb3-fog report benchmarks/results/halfcheetah_noflip_faithful benchmarks/results/halfcheetah_noflip_ablation \
#       --at-steps 1600000 --out benchmarks/results/halfcheetah_noflip_ablation/report.md
# Without --set it runs the base's cpu profile (2,000 epochs, ~50-90 min per run): not run yet.
name: halfcheetah_noflip_ablation
base: ../halfcheetah_noflip.yaml
profile: cpu
methods: [fog]
seeds: [0, 1, 2]
settings:
  phi_weighting_only: {score.name: halfcheetah_not_flipped}
  paper_score_only: {algo_kwargs.weighted_phi_objective: false}
