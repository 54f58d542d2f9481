# Lower-body stage (paper Sec. III-C, IV-A): the floating G1 walks to (v*_x, w*_z) while
# exerting f*; the frozen upper policy drives the arms. Only what differs from the schema's
# defaults (stages/lower.py, the one place of every other value) is set here.
defaults:
  - /schema/stage/lower@_here_
name: lower
iterations: 15000            # Table I
policy_obs: [joint_pos_rel, joint_vel, base_ang_vel_b, projected_gravity_b, last_action,
             velocity_command, force_command, force_sign]
# privileged critic (Table I): the true root linear velocity
critic_obs: [joint_pos_rel, joint_vel, base_ang_vel_b, projected_gravity_b, last_action,
             velocity_command, force_command, force_sign, base_lin_vel_b]
# ours: f* is 0 N until the curriculum's first raise; a running std of ~0 then read 2 N as +10
# (the normaliser's clip) for millions of steps. 10 N keeps 0-50 N inside 0..5 (docs/results.md)
obs_std_floor: {force_command: 10.0}
# Table II, lower-body column; joint terms act on the learner's 15 joints
rewards:
  track_lin_vel_xy: {weight: 1.0, params: {std: 0.5}}
  lin_vel_z: {weight: -1.0}
  track_ang_vel_z: {weight: 1.0, params: {std: 0.5}}
  ang_vel_xy: {weight: -0.05}
  head_ang_vel_xy: {weight: -0.5}
  termination: {weight: -200.0}
  joint_acc: {weight: -2.5e-7, params: {first: 0, count: 15}}
  joint_power: {weight: -1.0e-3, params: {first: 0, count: 15}}
  joint_pos_limits: {weight: -2.0, params: {soft_ratio: 0.9, first: 0, count: 15}}
  collision: {func: undesired_contacts, weight: -1.0, params: {threshold_n: 1.0}}
  upright: {weight: -1.0}
  feet_air_time: {weight: 0.15}
  feet_slide: {weight: -0.25}
  feet_stumble: {weight: -2.0}
  feet_force: {weight: -3.0e-3}
  deviation_waist: {func: joint_deviation, weight: -1.2, params: {joints: [waist_roll_joint, waist_pitch_joint]}}
  deviation_hip: {func: joint_deviation, weight: -0.15, params: {joints: [left_hip_yaw_joint, right_hip_yaw_joint]}}
  deviation_knee: {func: joint_deviation, weight: -0.02, params: {joints: [left_knee_joint, right_knee_joint]}}
  deviation_ankle: {func: joint_deviation, weight: -0.02, params: {joints: [left_ankle_pitch_joint, left_ankle_roll_joint, right_ankle_pitch_joint, right_ankle_roll_joint]}}
  action_rate: {func: action_rate_of, weight: -0.01, params: {first: 0, count: 15}}
