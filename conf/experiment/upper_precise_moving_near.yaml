# @package _global_
# upper_precise_moving (moving goals) with upper_precise_near's near-mirrored pairs; a branch
# of runs/upper/precise_moving:
#   python -m locomanip.train stage=upper experiment=upper_precise_moving_near resume=runs/upper/precise_moving_near
defaults:
  - upper_precise_moving
stage:
  workspace:
    mirror: false
    pair_spread_rad: 0.3
