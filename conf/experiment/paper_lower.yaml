# @package _global_
# The paper's lower-body recipe and nothing of ours: Table I (4096 envs, 15000 iterations,
# action scale 0.1, [512, 256, 128]), G^l = [v*_x, w*_z, f*] (no push/pull sign input), the
# per-env force curriculum, no rest cycles, no normaliser floor, Alg. 1's goals for the frozen
# arms without our self-collision filter. The frozen upper policy is stage.upper_policy: to run
# the paper end to end, give it the run of experiment=paper_upper.
#   python -m locomanip.train stage=lower experiment=paper_lower stage.upper_policy=runs/upper/<paper_upper run>
env:
  num_envs: 4096
stage:
  policy_obs: [joint_pos_rel, joint_vel, base_ang_vel_b, projected_gravity_b, last_action,
               velocity_command, force_command]
  critic_obs: [joint_pos_rel, joint_vel, base_ang_vel_b, projected_gravity_b, last_action,
               velocity_command, force_command, base_lin_vel_b]
  obs_std_floor: {force_command: 0.0}   # 0: no floor (a merge cannot delete the stage yaml's key)
  velocity: {rest_prob: 0.0}
  force: {scope: env, mix_prob: 0.0, zero_prob: 0.0}
  workspace:
    collision_free: false
