stage:
  name: delta
  episode_length_s: 20.0
  action_scale: 0.1
  policy_obs:
  - joint_pos_rel
  - joint_vel
  - base_ang_vel_b
  - projected_gravity_b
  - last_action
  - delta_last_action
  - delta_target
  - gait_phase
  - delta_height_error
  - delta_height_error_integral
  critic_obs:
  - joint_pos_rel
  - joint_vel
  - base_ang_vel_b
  - projected_gravity_b
  - last_action
  - delta_last_action
  - delta_target
  - gait_phase
  - delta_height_error
  - base_lin_vel_b
  - hand_pose_w
  - delta_height_error_integral
  iterations: 3000
  obs_history_frames: 0
  obs_std_floor:
    delta_height_error_integral: 0.02
  rewards:
    termination:
      weight: -200.0
      params: {}
      func: null
    collision:
      weight: -1.0
      params:
        threshold_n: 1.0
      func: undesired_contacts
    delta_action_rate:
      weight: -0.5
      params: {}
      func: null
    delta_action:
      weight: -0.02
      params: {}
      func: null
    hand_height:
      weight: -10.0
      params: {}
      func: null
    hand_orientation:
      weight: -6.0
      params: {}
      func: null
    hand_height_fine:
      weight: 5.0
      params:
        std: 0.03
        reduce: worst
      func: hand_height_exp
    hand_vel_z:
      weight: -30.0
      params:
        reduce: worst
      func: hand_vel_z_l2
  frozen_sha256:
    pretrained:upper: aa1cbfa1f8fa86d5b7ea848cf03c632bee17b16a834c06547cf7c5be99766887
    pretrained:lower@c673d7f3: c673d7f3ded5eea72c041d64b54547c81f4c0ed0e6e6e1044fd249a78ef0c654
    pretrained:lower_squat: f88e332ba2ca1f00771e7bf39d1aa693aa5f21a3242f333af82131b9750c0fb2
  upper_policy: pretrained:upper
  lower_policy: pretrained:lower@c673d7f3
  squat_policy: pretrained:lower_squat
  squat_share: 0.5
  upper_query: per_arm
  goal_period_s: 5.0
  target:
    height_m:
    - 0.85
    - 1.0
    angle_rad:
    - -1.5707963267948966
    - 1.5707963267948966
    period_s: 5.0
    level_prob: 0.0
    integral_clip_ms: 0.1
    integral_window_m: null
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
    curriculum: false
    sampling: paper
    f_max_init_n: 40.0
    step_n: 2.0
    cap_n: 50.0
    eps_lin: 0.3
    eps_ang: 0.45
    eps_dis_m: 4.0
    scope: env
    mix_prob: 0.0
    zero_prob: 0.0
    sign_obs: always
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
    hand_load_prob: 0.25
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
  model_variant: floating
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
  - 512
  - 256
  - 128
  critic_hidden:
  - 512
  - 256
  - 128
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
iterations: 4600
save_every: 10
milestone_every: 50
resume: runs/delta/int7799_3339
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
run_dir: runs/delta/int7799_3339
parent: runs/delta/sq50_2599@3339
smoke: false
