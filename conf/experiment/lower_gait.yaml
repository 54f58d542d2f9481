# @package _global_
# lower_recipe plus a gait clock (ours; unitree_rl_gym's G1 recipe): the policy observes the
# phase, gait_contact rewards feet whose contact matches it, feet_swing_height asks swinging
# feet for 8 cm. Measured against lower_recipe in docs/results.md. The reference run:
# resume=runs/lower/gait_smooth_arms.
defaults:
  - lower_recipe
stage:
  gait: {enabled: true, period_s: 0.8, offset: 0.5, stance: 0.55}
  policy_obs: [joint_pos_rel, joint_vel, base_ang_vel_b, projected_gravity_b, last_action,
               velocity_command, force_command, force_sign, gait_phase]
  critic_obs: [joint_pos_rel, joint_vel, base_ang_vel_b, projected_gravity_b, last_action,
               velocity_command, force_command, force_sign, gait_phase, base_lin_vel_b]
  rewards:
    gait_contact: {weight: 0.18}
    feet_swing_height: {weight: -20.0, params: {height_m: 0.08}}
