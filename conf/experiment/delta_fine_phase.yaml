# @package _global_
# delta_fine plus two more changes of ours, for the walk's gait-periodic hand oscillation:
# - the gait clock (gait_phase: sin and cos of the frozen lower policy's clock, the one the
#   deploy controller counts from its own ticks) in the delta policy's and critic's inputs, so
#   the compensation can be timed to the gait instead of inferred from the leg joints;
# - algo.init_std 0.3 (from 1.0): a^h is scaled by 0.1, so std 1 jitters every hand goal by
#   10 cm / 0.1 rad at 50 Hz, more than the 2 cm oscillation being corrected, and the
#   action-rate term dominates the return until the noise shrinks (~0.7 after 150 iterations
#   of runs/delta/ref).
# Needs a lower policy trained with the gait clock (the shipped one is).
#   python -m locomanip.train stage=delta experiment=delta_fine_phase run_dir=runs/delta/fine_phase
defaults:
  - delta_fine
stage:
  policy_obs: [joint_pos_rel, joint_vel, base_ang_vel_b, projected_gravity_b, last_action,
               delta_last_action, delta_target, gait_phase]
  critic_obs: [joint_pos_rel, joint_vel, base_ang_vel_b, projected_gravity_b, last_action,
               delta_last_action, delta_target, gait_phase, base_lin_vel_b, hand_pose_w]
algo:
  init_std: 0.3
