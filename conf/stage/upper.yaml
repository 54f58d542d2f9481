# Upper-body stage (paper Sec. III-B, IV-A): fixed torso, 14 arm joints, hand goals from FK.
defaults:
  - /schema/stage/upper@_here_
name: upper
action_scale: 0.5            # Table I
episode_length_s: 10.0
goal_period_s: 5.0           # a fresh goal twice per episode
goal_move_s: [0.0, 0.0]  # ours: a new goal moves there over U(lo, hi) s ([0, 0] = jumps, the paper)
orientation_encoding: rot6d  # continuous for the network; `euler` is the paper's
iterations: 3000             # Table I
policy_obs: [joint_pos_rel, joint_vel, last_action, hand_goal_torso]
critic_obs: [joint_pos_rel, joint_vel, last_action, hand_goal_torso]   # symmetric (Sec. IV-A)
# Terms by name (locomanip/mdp/rewards.py); weights in IsaacLab's per-second convention.
# The heuristic reward's weights and sigma are set by curriculum.phase; the values here are
# its Stage I. Sweep any of them: stage.rewards.collision.weight=-2,-1
rewards:
  heuristic_joint: {weight: 1.0, params: {sigma: 2.0}}
  heuristic_pose: {weight: 0.0}
  collision: {weight: -1.0, params: {threshold_n: 1.0}}
  action_rate: {weight: -1.0e-4}   # Table II: -1e-4 -> -0.1
  joint_vel: {weight: -1.0e-4}     # Table II: -1e-4 -> -2e-3
curriculum:
  # The proposed heuristic reward with the optimal sigma schedule (Table IV, first row).
  phase:
    enabled: true
    schedule:
      - {alpha_joint: 1.0, alpha_pose: 0.0, sigma: 2.0}
      - {alpha_joint: 1.0, alpha_pose: -0.2, sigma: 1.0}
      - {alpha_joint: 1.0, alpha_pose: -2.0, sigma: 0.8}
    window: 100
    threshold: 1.5
  # Table II's growing weights, linear over Table I's 3000 iterations: a shorter run follows
  # the same per-iteration curve rather than a compressed one. mode: linear | step | off
  action_rate: {enabled: true, term: action_rate, end: -0.1, iterations: 3000, mode: linear}
  joint_vel: {enabled: true, term: joint_vel, end: -2.0e-3, iterations: 3000, mode: linear}
workspace:
  x: [0.05, 0.55]
  y: [0.0, 0.55]
  z: [-0.35, 0.45]
  aperture_rad: 3.141592653589793   # delta = pi (Sec. IV-A)
  max_elbow_angle_rad: 1.5707963267948966
  collision_free: true   # our addition to Alg. 1: no goal whose q* self-collides
  mirror: true           # Alg. 1: the right goal mirrors the left (false: independent, ours)
  pair_spread_rad: null   # with mirror false: the pair within +-this [rad] per joint (null: independent)
  max_tries: 200   # acceptance is ~17%: 200 rounds leave a 1e-16 chance per goal
randomization:
  enabled: true
  static_friction: [0.6, 1.0]
  dynamic_friction: [0.4, 0.8]
  hand_mass_scale: [1.0, 1.5]
  joint_pos_scale: [0.5, 1.5]
  hand_force_interval_s: [2.0, 5.0]
  hand_force_n: [0.0, 35.0]
  hand_force_duration_s: 0.5
