# @package _global_
# The second phase of lower_jointref, for a policy that already steps (docs/results.md, "From
# stepping to walking"; reference run runs/lower/walk_ema03):
# - swing_joint_ref off, feet_phase down from 5 to 2. swing_joint_ref holds hip and ankle pitch
#   at the default pose in stance, i.e. it pays against the stance-leg sweep that walking
#   forward needs; with it on, the reference stepped in place for 46.7 M env steps at 0.10 m/s
#   under a 0.5 m/s command. Side by side: feet_phase 5 against 2 made no difference in 2 M env
#   steps, nor did the tracking weights at 2 in 4 M, so those stay the paper's.
# - upper_action_ema 0.3: the frozen arms' jitter yawed the pelvis (gyro |w_z| 0.56 rad/s at
#   w* = 0); filtered, 0.22, with a lower hand error (5.1 -> 4.5 cm) and a faster gait.
# Start it from a stepping checkpoint, e.g.
# python -m locomanip.train stage=lower experiment=lower_walk resume=runs/lower/walk_ema03
defaults:
  - lower_jointref
stage:
  upper_action_ema: 0.3
  rewards:
    feet_phase: {weight: 2.0}
    swing_joint_ref: {weight: 0.0}
