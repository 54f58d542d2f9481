# Upper-body stage (paper Sec. III-B, IV-A): fixed torso, 14 arm joints, hand goals from FK.
# Only what differs from the schema's defaults (stages/upper.py) is set here.
defaults:
  - /schema/stage/upper@_here_
name: upper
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
    schedule:
      - {alpha_joint: 1.0, alpha_pose: 0.0, sigma: 2.0}
      - {alpha_joint: 1.0, alpha_pose: -0.2, sigma: 1.0}
      - {alpha_joint: 1.0, alpha_pose: -2.0, sigma: 0.8}
  # Table II's growing weights, linear over Table I's 3000 iterations: a shorter run follows
  # the same per-iteration curve rather than a compressed one. mode: linear | step | off
  action_rate: {end: -0.1}
  joint_vel: {end: -0.002}
