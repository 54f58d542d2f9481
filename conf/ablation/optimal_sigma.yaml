# @package _global_
# Table IV, "optimal sigma": the proposed method. Hypothesis: a large initial sigma lets the
# joint-space term guide the arm near every goal fast (FK prior); sigma shrinking in moderate
# steps (2 -> 1 -> 0.8) while the task-space penalty grows (0 -> -0.2 -> -2) refines the
# pose, giving the best position and orientation errors (paper: 0.03 m / 0.11 rad).
ablation: optimal_sigma
stage:
  curriculum:
    phase:
      schedule:
        - {alpha_joint: 1.0, alpha_pose: 0.0, sigma: 2.0}
        - {alpha_joint: 1.0, alpha_pose: -0.2, sigma: 1.0}
        - {alpha_joint: 1.0, alpha_pose: -2.0, sigma: 0.8}
