# Generic floating-base G1: all 29 joints, stand upright. The foundation env.
defaults:
  - /schema/stage/whole_body@_here_
name: whole_body
iterations: 500
policy_obs: [joint_pos_rel, joint_vel, base_ang_vel_b, projected_gravity_b, last_action]
critic_obs: [joint_pos_rel, joint_vel, base_ang_vel_b, projected_gravity_b, last_action]
rewards:
  alive: {weight: 1.0}
  upright: {weight: -1.0}
  action_rate: {weight: -0.01}
