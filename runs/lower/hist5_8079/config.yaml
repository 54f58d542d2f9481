stage:
  name: lower
  episode_length_s: 20.0
  action_scale: 0.1
  policy_obs:
  - joint_pos_rel
  - joint_vel
  - base_ang_vel_b
  - projected_gravity_b
  - last_action
  - velocity_command
  - force_command
  - force_sign
  - gait_phase
  - joint_pos_rel_history
  - joint_vel_history
  - base_ang_vel_b_history
  - projected_gravity_b_history
  - last_action_history
  critic_obs:
  - joint_pos_rel
  - joint_vel
  - base_ang_vel_b
  - projected_gravity_b
  - last_action
  - velocity_command
  - force_command
  - force_sign
  - gait_phase
  - base_lin_vel_b
  iterations: 15000
  obs_history_frames: 5
  obs_std_floor:
    force_command: 10.0
  rewards:
    track_lin_vel_xy:
      weight: 2.0
      params:
        std: 0.5
      func: null
    lin_vel_z:
      weight: -1.0
      params: {}
      func: null
    track_ang_vel_z:
      weight: 2.0
      params:
        std: 0.5
      func: null
    ang_vel_xy:
      weight: -0.05
      params: {}
      func: null
    head_ang_vel_xy:
      weight: -0.5
      params: {}
      func: null
    termination:
      weight: -200.0
      params: {}
      func: null
    joint_acc:
      weight: -2.5e-07
      params:
        first: 0
        count: 15
      func: null
    joint_power:
      weight: -0.001
      params:
        first: 0
        count: 15
      func: null
    joint_pos_limits:
      weight: -2.0
      params:
        soft_ratio: 0.9
        first: 0
        count: 15
      func: null
    collision:
      weight: -1.0
      params:
        threshold_n: 1.0
      func: undesired_contacts
    upright:
      weight: -1.0
      params: {}
      func: null
    feet_air_time:
      weight: 0.15
      params: {}
      func: null
    feet_slide:
      weight: -0.25
      params: {}
      func: null
    feet_stumble:
      weight: -2.0
      params: {}
      func: null
    feet_force:
      weight: -0.003
      params: {}
      func: null
    deviation_waist:
      weight: -1.2
      params:
        joints:
        - waist_roll_joint
        - waist_pitch_joint
      func: joint_deviation
    deviation_hip:
      weight: -0.15
      params:
        joints:
        - left_hip_yaw_joint
        - right_hip_yaw_joint
      func: joint_deviation
    deviation_knee:
      weight: -0.02
      params:
        joints:
        - left_knee_joint
        - right_knee_joint
      func: joint_deviation
    deviation_ankle:
      weight: -0.02
      params:
        joints:
        - left_ankle_pitch_joint
        - left_ankle_roll_joint
        - right_ankle_pitch_joint
        - right_ankle_roll_joint
      func: joint_deviation
    action_rate:
      weight: -0.01
      params:
        first: 0
        count: 15
      func: action_rate_of
    gait_contact:
      weight: 0.18
      params: {}
      func: null
    feet_swing_height:
      weight: -20.0
      params:
        height_m: 0.08
      func: null
    feet_phase:
      weight: 0.0
      params:
        swing_height_m: 0.08
        stand_height_m: 0.035
        std_m: 0.05
      func: null
    swing_joint_ref:
      weight: 0.0
      params:
        hip_pitch_rad: -0.3
        knee_rad: 0.6
        ankle_pitch_rad: -0.3
        std_rad: 0.5
      func: null
    track_lin_fine:
      weight: 2.0
      params:
        std: 0.2
      func: track_lin_vel_xy
    track_ang_fine:
      weight: 1.5
      params:
        std: 0.3
      func: track_ang_vel_z
  frozen_sha256:
    pretrained:upper: aa1cbfa1f8fa86d5b7ea848cf03c632bee17b16a834c06547cf7c5be99766887
  upper_action_scale: 0.5
  upper_policy: pretrained:upper
  goal_period_s: 5.0
  upper_ramp_iterations: 300
  upper_action_ema: 0.3
  upper_query: joint
  only_positive_rewards: false
  disturbance_ramp_iterations: 400
  gait:
    enabled: true
    period_s: 0.8
    offset: 0.5
    stance: 0.55
  height:
    enabled: false
    range_m:
    - 0.68
    - 0.78
    period_s: 10.0
    rate_mps: 0.0
    posture: false
    nominal_m: 0.78
    stance_rad:
    - 0.0
    - 0.0
    - 0.0
  workspace:
    x:
    - 0.05
    - 0.55
    'y':
    - 0.0
    - 0.55
    z:
    - -0.35
    - 0.45
    aperture_rad: 3.141592653589793
    max_elbow_angle_rad: 1.5707963267948966
    collision_free: true
    max_tries: 200
    mirror: true
    pair_spread_rad: null
  velocity:
    lin_vel_x:
    - -0.6
    - 1.0
    ang_vel_z:
    - -1.5707963267948966
    - 1.5707963267948966
    period_s: 10.0
    rest_prob: 0.1
  force:
    enabled: true
    curriculum: true
    sampling: paper
    f_max_init_n: 0.0
    step_n: 2.0
    cap_n: 50.0
    eps_lin: 0.3
    eps_ang: 0.45
    eps_dis_m: 4.0
    scope: global
    mix_prob: 0.2
    zero_prob: 0.3
    sign_obs: with_force
    load_mass_kg:
    - 0.0
    - 0.0
    load_resistance_scale:
    - 1.0
    - 1.0
    load_filter_s: 0.1
  randomization:
    enabled: true
    static_friction:
    - 0.6
    - 1.0
    dynamic_friction:
    - 0.4
    - 0.8
    hand_mass_scale:
    - 1.0
    - 1.5
    joint_pos_scale:
    - 0.5
    - 1.5
    hand_force_interval_s:
    - 2.0
    - 5.0
    hand_force_n:
    - 0.0
    - 35.0
    hand_force_duration_s: 0.5
    action_delay_ms:
    - 0.0
    - 0.0
    hand_load_prob: 0.0
    hand_load_kg:
    - 0.0
    - 4.0
    hand_load_onset_s:
    - 1.0
    - 10.0
    start_only: false
    torso_mass_offset_kg:
    - -5.0
    - 5.0
    root_velocity:
    - -0.5
    - 0.5
    push_interval_s:
    - 10.0
    - 15.0
    push_velocity:
    - -1.0
    - 1.0
  min_pelvis_height_m: 0.4
  max_tilt_cos: 0.5
device: cpu
env:
  num_envs: 1024
  num_threads: 1
  decimation: 4
  action_clip: 10.0
  nan_actions: reset
  backend: mjbatch
  nconmax: 48
  njmax: 256
algo:
  steps_per_env: 24
  epochs: 5
  minibatches: 4
  gamma: 0.99
  lam: 0.95
  clip_eps: 0.2
  value_coef: 1.0
  entropy_coef: 0.005
  max_grad_norm: 1.0
  learning_rate: 0.001
  lr_schedule: adaptive
  lr_decay_start: 0
  lr_decay_iterations: 1000
  lr_final: 0.0001
  entropy_final: null
  desired_kl: 0.01
  lr_min: 1.0e-05
  lr_max: 0.01
  init_std: 0.3
  max_std: 0.2
  actor_hidden:
  - 256
  - 128
  - 64
  critic_hidden:
  - 256
  - 128
  - 64
  activation: elu
  normalize_obs: true
  obs_norm_warm_start: rollout
  torch_threads: 1
logger:
  wandb:
    mode: offline
    project: locomanip
    entity: null
  rerun:
    enabled: true
    eval_every: 0
    eval_steps: 250
  progress: true
  print_every: 10
dist:
  backend: auto
  timeout_s: 300.0
ablation: none
seed: 0
iterations: 15000
save_every: 20
milestone_every: 50
resume: runs/lower/hist5_8079
init_from: null
checkpoint: null
eval:
  num_goals: 1000
  seed: 12345
  settle_s: 2.0
  measure_s: 0.5
  randomization: false
  episodes_per_cell: 100
  episode_s: 20.0
run_dir: runs/lower/hist5_8079
parent: runs/lower/fine2x6279@8079
smoke: false
