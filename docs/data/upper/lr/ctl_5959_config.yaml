stage:
  name: upper
  episode_length_s: 10.0
  action_scale: 0.5
  policy_obs:
  - joint_pos_rel
  - joint_vel
  - last_action
  - hand_goal_torso
  critic_obs:
  - joint_pos_rel
  - joint_vel
  - last_action
  - hand_goal_torso
  iterations: 3000
  obs_std_floor: {}
  rewards:
    heuristic_joint:
      weight: 1.0
      params:
        sigma: 2.0
      func: null
    heuristic_pose:
      weight: 0.0
      params: {}
      func: null
    collision:
      weight: -1.0
      params:
        threshold_n: 1.0
      func: null
    action_rate:
      weight: -0.0001
      params: {}
      func: null
    joint_vel:
      weight: -0.0001
      params: {}
      func: null
    hand_position_exp:
      weight: 1.0
      params:
        std: 0.03
      func: null
    hand_orientation_exp:
      weight: 1.0
      params:
        std: 0.075
      func: null
  frozen_sha256: {}
  goal_period_s: 5.0
  goal_move_s:
  - 0.0
  - 0.0
  orientation_encoding: rot6d
  curriculum:
    phase:
      enabled: true
      schedule:
      - alpha_joint: 1.0
        alpha_pose: 0.0
        sigma: 2.0
      - alpha_joint: 1.0
        alpha_pose: -0.2
        sigma: 1.0
      - alpha_joint: 1.0
        alpha_pose: -2.0
        sigma: 0.8
      window: 100
      threshold: 1.5
    action_rate:
      enabled: true
      term: action_rate
      end: -0.01
      iterations: 3000
      mode: step
    joint_vel:
      enabled: true
      term: joint_vel
      end: -0.0005
      iterations: 3000
      mode: step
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
device: cpu
env:
  num_envs: 512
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
  lr_schedule: decay
  lr_decay_start: 1100
  lr_decay_iterations: 2000
  lr_final: 0.0001
  entropy_final: 0.0
  desired_kl: 0.01
  lr_min: 1.0e-05
  lr_max: 0.01
  init_std: 1.0
  max_std: 0.1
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
    enabled: false
    eval_every: 0
    eval_steps: 250
  progress: false
  print_every: 10
dist:
  backend: auto
  timeout_s: 300.0
ablation: none
seed: 0
iterations: 9000
save_every: 20
milestone_every: 100
resume: runs/upper/narrow3_5639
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
run_dir: runs/upper/ctl_5959
parent: runs/upper/narrow3_5639@5959
smoke: false
