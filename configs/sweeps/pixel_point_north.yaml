# Pixel FoG vs pixel METRA on the point seen from above (configs/pixel_point_north.yaml): 3 seeds each,
# 400 epochs (160,000 env steps), ~25-40 min per run on one CPU core.
#   sb3-fog sweep configs/sweeps/pixel_point_north.yaml --workers 1
#   sb3-fog report runs/pixel_point_north
name: pixel_point_north
base: ../pixel_point_north.yaml
methods: [fog, metra]
seeds: [0, 1, 2]
