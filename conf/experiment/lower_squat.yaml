# @package _global_
# lower_gait plus the squat extension (ours; the paper's G^l has no height): a pelvis-height
# command h* ~ U(0.68, 0.78) m that the policy observes and track_base_height rewards.
defaults:
  - lower_gait
stage:
  height: {enabled: true, range_m: [0.68, 0.78], period_s: 10.0}
  policy_obs: [joint_pos_rel, joint_vel, base_ang_vel_b, projected_gravity_b, last_action,
               velocity_command, force_command, force_sign, gait_phase, height_command]
  critic_obs: [joint_pos_rel, joint_vel, base_ang_vel_b, projected_gravity_b, last_action,
               velocity_command, force_command, force_sign, gait_phase, height_command, base_lin_vel_b]
  rewards:
    track_base_height: {weight: 1.0, params: {std: 0.05}}
