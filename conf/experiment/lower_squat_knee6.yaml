# @package _global_
# lower_squat_knee with the knee weight tripled (-6). lower_squat_ft_wide plus joint-space guidance for the squat (ours): squat_knee_l2 pays
# -(mean knee - k*(h*))^2 with k* the default knee plus 9 rad per metre of commanded drop
# below the 0.76 m the policy stands at. runs/lower/squat_ft_wide's pelvis stayed at
# 0.757-0.761 m for every h* in 0.68-0.80 m (docs/results.md). A branch of it:
#   python -m locomanip.train stage=lower experiment=lower_squat_knee6 resume=runs/lower/squat_knee6
defaults:
  - lower_squat_ft_wide
stage:
  rewards:
    squat_knee_l2: {weight: -6.0}
