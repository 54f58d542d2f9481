# @package _global_
# The squat extension with the posture prior (ours): lower_squat_ft (pretrained:lower's config
# plus h* in both observation groups and track_base_height) with the legs' default pose
# following h* (stage.height.posture, robot/squat.py) and h* moving to each draw at 0.1 m/s.
# Without the prior a 10 cm squat needs knee actions of ~8.8 at the 0.1 action scale, and the
# fine-tunes squat_ft / squat_ft_wide / squat_knee / squat_knee6 never lowered the pelvis.
# With it the shipped walking policy, unchanged, already lowers its pelvis for every h*
# (zero-shot; docs/results.md); the fine-tune teaches it how far. Started from pretrained:lower
# (init_from: the new h* input gets zero weights), the ramps off as it starts trained:
#   python -m locomanip.train stage=lower experiment=lower_squat_posture init_from=pretrained:lower run_dir=runs/lower/squat_posture
defaults:
  - lower_squat_ft
stage:
  # stance_rad: the legs' pose pretrained:lower stands at, from the default pose (knee +0.33,
  # ankle -0.155 rad, measured at v* = 0, h* = 0.78; docs/results.md); the IK starts there. From
  # the default pose instead (0, 0, 0: runs/lower/squat_posture_stance0) the same offsets
  # lowered the pelvis 14.6 cm for a 10 cm command, and 70 iterations did not correct it.
  height: {enabled: true, range_m: [0.68, 0.78], period_s: 10.0, rate_mps: 0.1, posture: true, nominal_m: 0.78,
           stance_rad: [0.0, 0.33, -0.155]}
  upper_ramp_iterations: 0
  disturbance_ramp_iterations: 0
