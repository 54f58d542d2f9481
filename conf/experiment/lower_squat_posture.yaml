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
  height: {enabled: true, range_m: [0.68, 0.78], period_s: 10.0, rate_mps: 0.1, posture: true, nominal_m: 0.78}
  upper_ramp_iterations: 0
  disturbance_ramp_iterations: 0
