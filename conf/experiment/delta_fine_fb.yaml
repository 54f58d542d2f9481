# @package _global_
# delta_fine plus three changes of ours, for the walk's gait-periodic hand oscillation:
# - delta_height_error (d*_z - d_z per hand, world frame) in the policy's input: the paper's
#   s_t has no hand height, so the policy must infer the error it corrects from the joints.
#   With it, and its own last a^h, the policy can act as an integrating feedback. Measured
#   bound: a privileged PI law on the true heights (kp 1.5, ki 15 /s) takes the walk's
#   oscillation from 1.80 to 1.20 cm (docs/results.md). Deployable: the hand's world height is
#   the torso's world pose, which the delta chain needs anyway for F, applied to the hand's
#   forward-kinematics position (deploy/observations.py).
# - the gait clock (gait_phase, the frozen lower policy's; the controller counts it from its
#   ticks), so the correction can be timed to the gait;
# - algo.init_std 0.3 (from 1.0): a^h is scaled by 0.1, so std 1 jitters the hand goals by
#   10 cm / 0.1 rad at 50 Hz, more than the 2 cm being corrected.
# Needs a lower policy trained with the gait clock (the shipped one is).
#   python -m locomanip.train stage=delta experiment=delta_fine_fb run_dir=runs/delta/fine_fb
defaults:
  - delta_fine
stage:
  policy_obs: [joint_pos_rel, joint_vel, base_ang_vel_b, projected_gravity_b, last_action,
               delta_last_action, delta_target, gait_phase, delta_height_error]
  critic_obs: [joint_pos_rel, joint_vel, base_ang_vel_b, projected_gravity_b, last_action,
               delta_last_action, delta_target, gait_phase, delta_height_error, base_lin_vel_b, hand_pose_w]
algo:
  init_std: 0.3
