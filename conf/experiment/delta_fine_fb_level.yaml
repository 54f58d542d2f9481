# @package _global_
# delta_fine_fb plus a share of level targets (ours): half of the G^h draws set roll* = pitch* = 0
# for both hands (heights still U(0.85, 1.0)); the rest are the paper's U(-pi/2, pi/2). Every
# scenario of the paper holds the hands level (walk, squat, payload, the cart's bar), and there
# the upper policy can reach the orientation, so the height and orientation terms pay for the
# correction instead of for goals it cannot track. Branch of runs/delta/fine_fb (docs/results.md):
#   python -m locomanip.train stage=delta experiment=delta_fine_fb_level resume=runs/delta/fine_fb_level
defaults:
  - delta_fine_fb
stage:
  target:
    level_prob: 0.5
