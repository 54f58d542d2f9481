# @package _global_
# The second phase of lower_jointref, for a policy that already steps: swing_joint_ref off and
# feet_phase down from 5 to 2. swing_joint_ref holds hip and ankle pitch at the default pose in
# stance, i.e. it pays against the stance-leg sweep that walking forward needs; with it on, the
# reference run stepped in place for 46.7 M env steps at 0.10 m/s under a 0.5 m/s command.
# Branches of that run, side by side (docs/results.md, "From stepping to walking"): feet_phase 5
# against 2 (no difference in 2 M env steps), and the tracking weights at 2 (none in 4 M), so the
# weights stay the paper's. Start it from a stepping checkpoint, e.g.
# python -m locomanip.train stage=lower experiment=lower_walk resume=runs/lower/walk_fp2
defaults:
  - lower_jointref
stage:
  rewards:
    feet_phase: {weight: 2.0}
    swing_joint_ref: {weight: 0.0}
