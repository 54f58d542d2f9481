# @package _global_
# upper_precise_moving (moving goals) with independent goals for the two hands
# (upper_precise_indep's change); a branch of runs/upper/precise_moving:
#   python -m locomanip.train stage=upper experiment=upper_precise_moving_indep resume=runs/upper/precise_moving_indep
defaults:
  - upper_precise_moving
stage:
  workspace:
    mirror: false
