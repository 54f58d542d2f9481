# @package _global_
# The lower recipe with a short observation history (ours): the actor also reads its joints,
# IMU and previous actions over the last 5 steps (0.1 s; transforms/history.py, oldest first).
# It observes neither its base velocity nor the pushes on its hands, which cost it most of its
# Table III tracking error (docs/results.md, "What in Table III costs the lower its tracking");
# a history shows what they have done to its body. The critic's inputs are unchanged (it reads
# the true base velocity). A trained lower gets the inputs with zero weights, so the branch
# starts as the policy it came from (python -m locomanip.rl.widen, docs/runs.md):
#   python -m locomanip.rl.widen runs/lower/<run> run_dir=runs/lower/<new> groups=policy frames=5 \
#     key=joint_pos_rel_history,joint_vel_history,base_ang_vel_b_history,projected_gravity_b_history,last_action_history \
#     dim=75,75,15,15,75
#   python -m locomanip.train stage=lower experiment=lower_history resume=runs/lower/<new>
defaults:
  - lower
  - _self_

stage:
  obs_history_frames: 5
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
