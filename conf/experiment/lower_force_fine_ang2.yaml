# @package _global_
# lower_force_fine with the angular-tracking weight doubled (ours; Table II: 1). The lin-track
# weight went to 2 in lower_force_fast, which halved what turning is worth against walking
# straight; at v* = 1 m/s the robot turned to 0.52-0.58 rad/s error under w* = +-1 rad/s, and
# the f* = 0 ang error rose past the gate's 0.3. Branch runs/lower/walk_fine_ang2 (from
# walk_zero30_fine at 5719) measures it against its parent at equal env steps; the shipped
# pretrained:lower is runs/lower/walk_fine6019_ang2 (from walk_zero30_fine at 6019), continued by
#   python -m locomanip.train stage=lower experiment=lower_force_fine_ang2 resume=runs/lower/walk_fine6019_ang2
defaults:
  - lower_force_fine
stage:
  rewards:
    track_ang_vel_z:
      weight: 2.0
