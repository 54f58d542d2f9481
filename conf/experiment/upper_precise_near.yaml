# @package _global_
# upper_precise with near-mirrored goal pairs (ours): the right goal mirrors a second left
# sample whose joints lie within +-0.3 rad of the first's (stage.workspace.mirror=false,
# pair_spread_rad=0.3). Fully independent pairs (upper_precise_indep) start upper_precise at
# 15 cm and did not move in 1.5 M env steps; within 0.3 rad it starts at 4.8 cm (2.7 cm on
# Alg. 1's mirrored pairs), a step the policy can take (docs/results.md). A branch of
# runs/upper/precise:
#   python -m locomanip.train stage=upper experiment=upper_precise_near resume=runs/upper/precise_near
defaults:
  - upper_precise
stage:
  workspace:
    mirror: false
    pair_spread_rad: 0.3
