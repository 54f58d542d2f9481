# @package _global_
# lower_squat_knee with the knee guidance tripled (-6); a branch of runs/lower/squat_ft_wide:
#   python -m locomanip.train stage=lower experiment=lower_squat_knee6 resume=runs/lower/squat_knee6
defaults:
  - lower_squat_knee
stage:
  rewards:
    squat_knee_l2: {weight: -6.0}
