# Delta-command stage (paper Sec. III-D, IV-C): frozen upper and lower policies; the learner
# offsets both hands' world-frame height, roll and pitch. Only what differs from the schema's
# defaults (stages/delta.py) is set here.
defaults:
  - /schema/stage/delta@_here_
name: delta
# s_t (29 joints, IMU, a_{t-1}), a^h_{t-1}, G^h; the critic adds the root velocity and the
# hands' world poses (Table I)
policy_obs: [joint_pos_rel, joint_vel, base_ang_vel_b, projected_gravity_b, last_action,
             delta_last_action, delta_target]
critic_obs: [joint_pos_rel, joint_vel, base_ang_vel_b, projected_gravity_b, last_action,
             delta_last_action, delta_target, base_lin_vel_b, hand_pose_w]
# Table II, delta-command column
rewards:
  termination: {weight: -200.0}
  collision: {func: undesired_contacts, weight: -1.0, params: {threshold_n: 1.0}}
  delta_action_rate: {weight: -0.5}
  delta_action: {weight: -0.02}
  hand_height: {weight: -10.0}
  hand_orientation: {weight: -6.0}
