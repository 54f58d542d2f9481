# Delta-command stage (paper Sec. III-D, IV-C): frozen upper and lower policies; the learner
# offsets both hands' world-frame height, roll and pitch. Values here; schema in stages/delta.py.
defaults:
  - /schema/stage/delta@_here_
name: delta
action_scale: 0.1            # Table I
episode_length_s: 20.0
iterations: 3000             # Table I
upper_policy: pretrained:upper
lower_policy: pretrained:lower   # the shipped walking policy (issue 9; runs/lower/walk_fine6019_ang2 at 6279)
goal_period_s: 5.0
target: {height_m: [0.85, 1.0], angle_rad: [-1.5707963267948966, 1.5707963267948966], period_s: 5.0}
# s_t (29 joints, IMU, a_{t-1}), a^h_{t-1}, G^h; the critic adds the root velocity and the
# hands' world poses (Table I)
policy_obs: [joint_pos_rel, joint_vel, base_ang_vel_b, projected_gravity_b, last_action,
             delta_last_action, delta_target]
critic_obs: [joint_pos_rel, joint_vel, base_ang_vel_b, projected_gravity_b, last_action,
             delta_last_action, delta_target, base_lin_vel_b, hand_pose_w]
velocity: {lin_vel_x: [-0.6, 1.0], ang_vel_z: [-1.5707963267948966, 1.5707963267948966], period_s: 10.0, rest_prob: 0.1}
force:
  enabled: true
  curriculum: false          # the lower policy's commands as in its training, f_max fixed
  sampling: paper
  f_max_init_n: 40.0
# Table II, delta-command column
rewards:
  termination: {weight: -200.0}
  collision: {func: undesired_contacts, weight: -1.0, params: {threshold_n: 1.0}}
  delta_action_rate: {weight: -0.5}
  delta_action: {weight: -0.02}
  hand_height: {weight: -10.0}
  hand_orientation: {weight: -6.0}
workspace:
  x: [0.05, 0.55]
  y: [0.0, 0.55]
  z: [-0.35, 0.45]
  aperture_rad: 3.141592653589793
  max_elbow_angle_rad: 1.5707963267948966
  collision_free: true
  mirror: true           # Alg. 1: the right goal mirrors the left (false: independent, ours)
  pair_spread_rad: null   # with mirror false: the pair within +-this [rad] per joint (null: independent)
  max_tries: 200
randomization:               # Table III, delta column: every term
  enabled: true
  static_friction: [0.6, 1.0]
  dynamic_friction: [0.4, 0.8]
  hand_mass_scale: [1.0, 1.5]
  joint_pos_scale: [0.5, 1.5]
  hand_force_interval_s: [2.0, 5.0]
  hand_force_n: [0.0, 35.0]
  hand_force_duration_s: 0.5
  torso_mass_offset_kg: [-5.0, 5.0]
  root_velocity: [-0.5, 0.5]
  push_interval_s: [10.0, 15.0]
  push_velocity: [-1.0, 1.0]
