# @package _global_
# lower_force_fast plus zero_prob 0.3 and two precision kernels (ours). Table II's tracking
# kernels are wide (std 0.5): at the leading branch's errors (~0.2 m/s, ~0.3 rad/s per step)
# exp(-e^2/0.25) is 0.85-0.70, and its slope is what the policy climbs. A second, narrow kernel
# on the same errors adds slope where the walk already is, without changing the wide term's
# pay for a policy that is far off. Branch runs/lower/walk_zero30_fine (from
# walk_s0m20_lin2_zero30 at 5399) measures it against its parent at equal env steps:
#   python -m locomanip.train stage=lower experiment=lower_force_fine resume=runs/lower/walk_zero30_fine
defaults:
  - lower_force_fast
stage:
  force:
    zero_prob: 0.3
  rewards:
    track_lin_fine: {func: track_lin_vel_xy, weight: 1.0, params: {std: 0.2}}
    track_ang_fine: {func: track_ang_vel_z, weight: 0.5, params: {std: 0.3}}
