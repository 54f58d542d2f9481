# @package _global_
# lower_force plus three measured levers (ours; docs/results.md, "Walking faster lifts the force
# curriculum"). The branch runs/lower/walk_s0m20_lin2 trains with it:
#   python -m locomanip.train stage=lower experiment=lower_force_fast resume=runs/lower/walk_s0m20_lin2
# - sign_obs with_force: the push/pull input reads 0 without force, so the robot stands at v* = 0
# - mix_prob 0.2: a fifth of the cycles at f* ~ U(0, 50 N), so 40 N stops toppling it
# - lin-track weight 2 (Table II: 1): the robot walked 0.5 m/s at v* = 1, too slow for the 4 m
#   of C_dis, and f_max sat at 20 N; at weight 2 it went 20 -> 36 N in 440 iterations (10.8 M env steps)
defaults:
  - lower_force
stage:
  force:
    sign_obs: with_force
    mix_prob: 0.2
  rewards:
    track_lin_vel_xy:
      weight: 2.0
