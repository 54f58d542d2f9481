# Lower-body stage (paper Sec. III-C, IV-A): the floating G1 walks to (v*_x, w*_z) while
# exerting f*; the frozen upper policy drives the arms. Values here; schema in stages/lower.py.
defaults:
  - /schema/stage/lower@_here_
name: lower
action_scale: 0.1            # Table I
upper_action_scale: 0.5      # the frozen upper policy's own scale
upper_action_ema: 1.0        # ours: low-pass on the frozen arm action (1 = off, the paper)
upper_query: joint           # ours: per_arm asks the frozen upper policy once per arm, the other arm mirrored (joint = the paper)
episode_length_s: 20.0
iterations: 15000            # Table I
upper_policy: pretrained:upper
goal_period_s: 5.0
upper_ramp_iterations: 0     # ours: ramp the arm motion in over N iterations (0 = paper)
only_positive_rewards: false  # ours: legged_gym clip of the step reward at 0 (termination after)
disturbance_ramp_iterations: 0  # ours: Table III disturbances ramp in over N iterations (0 = paper)
policy_obs: [joint_pos_rel, joint_vel, base_ang_vel_b, projected_gravity_b, last_action,
             velocity_command, force_command, force_sign]
# privileged critic (Table I): the true root linear velocity
critic_obs: [joint_pos_rel, joint_vel, base_ang_vel_b, projected_gravity_b, last_action,
             velocity_command, force_command, force_sign, base_lin_vel_b]
# ours: f* is 0 N until the curriculum's first raise; a running std of ~0 then read 2 N as +10
# (the normaliser's clip) for millions of steps. 10 N keeps 0-50 N inside 0..5 (docs/results.md)
obs_std_floor: {force_command: 10.0}
velocity: {lin_vel_x: [-0.6, 1.0], ang_vel_z: [-1.5707963267948966, 1.5707963267948966], period_s: 10.0, rest_prob: 0.1}
force:
  enabled: true
  curriculum: true
  sampling: paper            # 0.1: 0, 0.4: U(0, f_max), 0.5: f_max
  f_max_init_n: 0.0
  step_n: 2.0
  cap_n: 50.0
  eps_lin: 0.3
  eps_ang: 0.45
  eps_dis_m: 4.0
  scope: env                 # ours: env (per-env f_max) | global (one for the batch)
  mix_prob: 0.0              # ours: share of cycles with f* ~ U(0, cap_n) whatever f_max (0 = paper)
  sign_obs: always           # ours: always (the sign input is s) | with_force (0 while f* = 0)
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
randomization:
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
