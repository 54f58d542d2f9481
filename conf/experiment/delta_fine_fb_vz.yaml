# @package _global_
# delta_fine_fb plus a penalty of ours on the palms' world-frame vertical velocity,
# -10 x sum over hands of v_z^2 (``hand_vel_z_l2``). The walk's gate measures the hands'
# gait-frequency oscillation (2.5 Hz, ~1.7 cm at a^h = 0); the height terms see it only mixed
# with the mean offset, and past 11 M env steps fine_fb's mean error kept falling while the
# oscillation grew back (docs/results.md). v_z is the oscillating part alone: at 1.7 cm it
# costs ~0.7 per step, at 1 cm ~0.25. Branch of runs/delta/fine_fb at 749:
#   python -m locomanip.train stage=delta experiment=delta_fine_fb_vz resume=runs/delta/fine_fb_vz
defaults:
  - delta_fine_fb
stage:
  rewards:
    hand_vel_z: {func: hand_vel_z_l2, weight: -10.0, params: {}}
