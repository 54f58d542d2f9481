# @package _global_
# delta_fine_fb_vz_std with the vertical-velocity penalty tripled (-30 x sum v_z^2): at -10 it
# is a quarter of the orientation term's per-step size (the largest, and mostly goals the
# frozen upper policy cannot reach), so most of the normalised advantage is about orientation.
# Branch of runs/delta/fine_fb_vz_std at 849, side by side with it at equal env steps:
#   python -m locomanip.train stage=delta experiment=delta_fine_fb_vz30_std resume=runs/delta/fine_fb_vz30_std
defaults:
  - delta_fine_fb_vz_std
stage:
  rewards:
    hand_vel_z: {func: hand_vel_z_l2, weight: -30.0, params: {}}
