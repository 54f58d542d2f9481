# @package _global_
# delta_fine_fb_vz with the policy's std capped at 0.2 (algo.max_std; fine_fb's crept from its
# init 0.30 to 0.36). a^h is scaled by 0.1, so std 0.36 jitters every hand goal by 3.6 cm at
# 50 Hz, twice the oscillation being corrected; the cap tests whether that noise is what keeps
# the correction from being learned. Branch of runs/delta/fine_fb at 749, side by side with
# delta_fine_fb_vz at equal env steps:
#   python -m locomanip.train stage=delta experiment=delta_fine_fb_vz_std resume=runs/delta/fine_fb_vz_std
defaults:
  - delta_fine_fb_vz
algo:
  max_std: 0.2
