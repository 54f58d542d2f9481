# @package _global_
# The walking phase of lower_jointref, for a policy that already steps. The lower reference run
# (runs/lower/walk_fp0_std02) trains with it:
#   python -m locomanip.train stage=lower experiment=lower_walk resume=runs/lower/walk_fp0_std02
# Each change was measured as a branch against its parent at equal env steps (docs/results.md,
# "From stepping to walking"):
# - swing_joint_ref off: its target is the default pose in stance, i.e. it pays against the
#   stance-leg sweep that walking forward needs; with it on the reference stepped in place
#   (0.10 m/s under a 0.5 m/s command at 46.7 M env steps).
# - feet_phase off (5 -> 2 -> 0): the step holds without it, and the policy moved faster
#   (0.33 against 0.28 m/s at v* = 0.5 at two probes). The tracking weights at 2 and a doubled
#   KL target made no difference, so those stay the paper's.
# - upper_action_ema 0.3: the frozen arms' jitter yawed the pelvis (gyro |w_z| 0.56 rad/s at
#   w* = 0); filtered 0.22, with a lower hand error (5.1 -> 4.5 cm).
# - algo.max_std 0.2: at the policy's std of ~0.35 the exploration noise alone kept the gyro's
#   |w_z| so high that no training cycle ever met the curriculum's C_ang; capped, 7 % do and
#   f_max moved for the first time.
defaults:
  - lower_jointref
stage:
  upper_action_ema: 0.3
  rewards:
    feet_phase: {weight: 0.0}
    swing_joint_ref: {weight: 0.0}
algo:
  max_std: 0.2
