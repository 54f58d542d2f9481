# @package _global_
# Table IV, "w/o pose": no task-space term (alpha_pose 0 throughout; Table IV's "-").
# Hypothesis: joint tracking alone reaches reasonable positions, but small proximal joint
# errors compound along the chain and degrade orientation (paper: 0.04 m / 0.21 rad).
ablation: wo_pose
stage:
  curriculum:
    phase:
      schedule:
        - {alpha_joint: 1.0, alpha_pose: 0.0, sigma: 2.0}
        - {alpha_joint: 1.0, alpha_pose: 0.0, sigma: 1.0}
        - {alpha_joint: 1.0, alpha_pose: 0.0, sigma: 0.8}
