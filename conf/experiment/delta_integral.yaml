# @package _global_
# The delta recipe with one more input of ours (pretrained:delta has it since 2026-12-24, so
# experiment=delta now lists it too and this file restates it): each hand's clipped
# integral of its height error, delta_height_error_integral [m s] (mdp/delta.py,
# DeltaTargetCommand), which the controller keeps on the robot. The residual squat and payload
# errors are steady ones that the error input alone has not removed (docs/results.md, "The goal
# channel can hold the squat"). Start from a trained delta with
#   python -m locomanip.rl.widen <run or checkpoint> run_dir=runs/delta/<new> key=delta_height_error_integral
# then: python -m locomanip.train stage=delta experiment=delta_integral resume=runs/delta/<new>
defaults:
  - delta
  - _self_

stage:
  policy_obs: [joint_pos_rel, joint_vel, base_ang_vel_b, projected_gravity_b, last_action, delta_last_action,
               delta_target, gait_phase, delta_height_error, delta_height_error_integral]
  critic_obs: [joint_pos_rel, joint_vel, base_ang_vel_b, projected_gravity_b, last_action, delta_last_action,
               delta_target, gait_phase, delta_height_error, base_lin_vel_b, hand_pose_w, delta_height_error_integral]
  # the integral's divisor in the observation normaliser: widen sets its mean 0 and variance 0, so
  # this floor is its scale (a 1 cm steady error reaches it in 2 s)
  obs_std_floor: {delta_height_error_integral: 0.02}
  target:
    integral_clip_ms: 0.1
