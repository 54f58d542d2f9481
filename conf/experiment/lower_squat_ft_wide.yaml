# @package _global_
# lower_squat_ft with a wider, heavier height reward (ours). In runs/lower/squat_ft (weight 2,
# std 5 cm) track_base_height sat flat at 1.2-1.3 of 2 from iteration 60 to 199: the policy kept
# standing at its usual height, where exp(-(dh/std)^2) pays ~0 for the lowest h* (10 cm under:
# e^-4) and so gives no gradient towards squatting. A 10 cm std pays e^-1 there and weight 4
# makes lowering worth more than the gait terms it costs. Continued from that run with
# init_from (same inputs, so every weight and normaliser statistic is copied); the upper and
# disturbance ramps are off since the policy starts trained under both:
#   python -m locomanip.train stage=lower experiment=lower_squat_ft_wide init_from=runs/lower/squat_ft run_dir=runs/lower/squat_ft_wide
defaults:
  - lower_squat_ft
stage:
  upper_ramp_iterations: 0
  disturbance_ramp_iterations: 0
  rewards:
    track_base_height: {weight: 4.0, params: {std: 0.1}}
