# @package _global_
# The paper's upper-body recipe and nothing of ours: Table I (4096 envs, 3000 iterations,
# action scale 0.5, [512, 256, 128] ELU), Table II's terms with their arrows grown linearly over
# the run, Table IV's optimal-sigma schedule on reward plateaus, Alg. 1's goals without our
# self-collision filter, and Euler-angle goal orientations. docs/deviations.md lists what the
# shipped recipe (experiment=upper_recipe) changes, and why.
#   python -m locomanip.train stage=upper experiment=paper_upper
env:
  num_envs: 4096
stage:
  orientation_encoding: euler
  workspace:
    collision_free: false
