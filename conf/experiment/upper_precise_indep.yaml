# @package _global_
# upper_precise with independent goals for the two hands (ours; stage.workspace.mirror=false).
# Alg. 1 mirrors the left arm's joints onto the right, so every goal pair the policy ever saw
# was symmetric, and it learned to read the two goals together: tracing a T (left) and a J
# (right) at once, each hand drifted after the other's goal (the J hand moved out along the
# T's bar, the T hand sank with the J's stem). The same policy traces two mirrored T's to
# 1.3 / 1.0 cm (docs/results.md). A branch of runs/upper/precise:
#   python -m locomanip.train stage=upper experiment=upper_precise_indep resume=runs/upper/precise_indep
defaults:
  - upper_precise
stage:
  workspace:
    mirror: false
