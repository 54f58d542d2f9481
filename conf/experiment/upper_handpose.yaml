# @package _global_
# upper_precise plus the hands' own pose as an input (ours; Table I's upper policy sees joints,
# last action and G^u only): hand_pose_torso, the palms' positions and rot6d orientations in
# the torso frame, which MuJoCo's (and the deploy controller's) forward kinematics give. The
# goal error is then one subtraction away instead of an FK the network has to learn.
# A fresh run from the shipped upper run through init_from (the new input starts with zero
# weights, so iteration 0 acts as pretrained:upper does): the phase schedule is pinned to its
# last phase and the smoothness weights to smooth_mild's values, since a fresh run would
# restart both.
#   python -m locomanip.train stage=upper experiment=upper_handpose init_from=runs/upper/smooth_mild run_dir=runs/upper/handpose
defaults:
  - upper_precise
stage:
  policy_obs: [joint_pos_rel, joint_vel, last_action, hand_goal_torso, hand_pose_torso]
  critic_obs: [joint_pos_rel, joint_vel, last_action, hand_goal_torso, hand_pose_torso]
  curriculum:
    phase:
      schedule: [{alpha_joint: 1.0, alpha_pose: -2.0, sigma: 0.8}]
    action_rate: {mode: "off"}
    joint_vel: {mode: "off"}
  rewards:
    action_rate: {weight: -0.01}
    joint_vel: {weight: -5.0e-4}
algo:
  learning_rate: 1.0e-4
  lr_schedule: fixed
  entropy_coef: 0.0
  entropy_final: null
iterations: 3000
