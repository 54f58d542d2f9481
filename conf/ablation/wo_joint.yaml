# @package _global_
# Table IV, "w/o joint": no joint-space term (alpha_joint 0; sigma unused, Table IV's "-").
# Hypothesis: without the FK prior the orientation error still falls fast but the position
# error falls slowly (paper: 0.05 m / 0.11 rad).
# Our reading of Table IV's Stage III alpha_pose "0": taken literally it would leave this
# group with no tracking reward at all in its last stage, which contradicts the row's good
# final errors. We read the three alpha_pose cells as shifted one column (Stage I -0.2, then
# -2, then "no further change"), i.e. Stage III keeps -2, exactly as the "-" cells of the
# other rows mean "unchanged".
ablation: wo_joint
stage:
  curriculum:
    phase:
      schedule:
        - {alpha_joint: 0.0, alpha_pose: -0.2, sigma: 2.0}
        - {alpha_joint: 0.0, alpha_pose: -2.0, sigma: 2.0}
        - {alpha_joint: 0.0, alpha_pose: -2.0, sigma: 2.0}
