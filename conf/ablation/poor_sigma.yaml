# @package _global_
# Table IV, "poor sigma". Hypothesis: an over-large sigma step (2 -> 0.5) makes the joint
# reward collapse, so the agent turns to the other terms and both errors grow
# (paper: 0.17 m / 1.32 rad). Table IV gives no Stage III sigma ("-"): it stays 0.5.
ablation: poor_sigma
stage:
  curriculum:
    phase:
      schedule:
        - {alpha_joint: 1.0, alpha_pose: 0.0, sigma: 2.0}
        - {alpha_joint: 1.0, alpha_pose: -0.2, sigma: 0.5}
        - {alpha_joint: 1.0, alpha_pose: -2.0, sigma: 0.5}
