# @package _global_
# lower_phase plus swing_joint_ref (ours): joint-space guidance for the swing, the lower-body
# analogue of the paper's r^joint for the arms. A reward on hip pitch / knee / ankle pitch
# following a swing curve on the gait clock, which the policy's actions move directly, where
# feet_phase only pays once a foot has left the floor. Both at weight 5 (lower_phase has
# feet_phase at 1), each measured against 1 as branches of a standing policy (docs/results.md):
# with these two the reference run steps in place. Reference: resume=runs/lower/jointref_w5_phase5.
defaults:
  - lower_phase
algo:
  lr_schedule: adaptive      # the KL rule (desired 0.01); lower_cpu's fixed 1e-3 ran at KL 0.03
stage:
  rewards:
    feet_phase: {weight: 5.0}
    swing_joint_ref: {weight: 5.0, params: {hip_pitch_rad: -0.3, knee_rad: 0.6, ankle_pitch_rad: -0.3, std_rad: 0.5}}
