# @package _global_
# The squat extension (ours; the paper's G^l has no height) as a fine-tune of the shipped lower
# policy: lower_force_fine_ang2 (pretrained:lower's config) plus the pelvis-height command
# h* ~ U(0.68, 0.78) m (resampled every 10 s) in both observation groups and a
# track_base_height reward. Started from pretrained:lower with init_from, which gives the new
# input zero weights, so the run starts as the shipped policy walks (its force curriculum at
# the 50 N cap it had reached, the learning rate where it ended):
#   python -m locomanip.train stage=lower experiment=lower_squat_ft init_from=pretrained:lower run_dir=runs/lower/squat_ft
defaults:
  - lower_force_fine_ang2
stage:
  height: {enabled: true, range_m: [0.68, 0.78], period_s: 10.0}
  policy_obs: [joint_pos_rel, joint_vel, base_ang_vel_b, projected_gravity_b, last_action,
               velocity_command, force_command, force_sign, gait_phase, height_command]
  critic_obs: [joint_pos_rel, joint_vel, base_ang_vel_b, projected_gravity_b, last_action,
               velocity_command, force_command, force_sign, gait_phase, height_command, base_lin_vel_b]
  # pretrained:lower's force curriculum ended at its 50 N cap: start there, not at 0
  force: {f_max_init_n: 50.0}
  rewards:
    track_base_height: {weight: 2.0, params: {std: 0.05}}
# a fine-tune: the adaptive-KL rate would start at 1e-3, where the shipped run ended at ~1e-4
algo:
  learning_rate: 1.0e-4
