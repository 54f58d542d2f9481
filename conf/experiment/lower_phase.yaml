# @package _global_
# lower_gait plus feet_phase (ours, after MuJoCo Playground's G1 recipe): a reward for feet that
# follow the gait clock's swing-height curve. lower_gait's terms give a planted foot nothing to
# climb (feet_swing_height is 0 for a foot that never lifts, gait_contact pays half for
# standing), and its reference run stood for 23.6 M env steps without a step; this term pays a
# standing robot 0.46 and a stepping one 1.0 per second. Measured in docs/results.md.
defaults:
  - lower_gait
stage:
  rewards:
    feet_phase: {weight: 1.0, params: {swing_height_m: 0.08, stand_height_m: 0.035, std_m: 0.05}}
