"""A generic floating-base G1 task: all 29 joints, stand upright. The foundation env that
benchmarks and tests use before (and beside) the paper's stages."""

from __future__ import annotations

import torch

from locomanip.envs.task import RewardTerm, Task
from locomanip.mdp import rewards
from locomanip.robot import g1

MIN_PELVIS_HEIGHT_M = 0.4  # below this the robot has fallen
MAX_TILT_COS = 0.5  # gravity z-component in the IMU frame above -0.5: tilted > 60 deg


class WholeBodyTask(Task):
    name = "whole_body"
    variant = "floating"

    def __init__(self, action_scale: float = g1.ACTION_SCALE_LOWER, episode_length_s: float = 20.0):
        super().__init__(g1.JOINT_NAMES, action_scale)
        self.episode_length_s = episode_length_s
        self.reward_terms = {
            "alive": RewardTerm(rewards.alive, 1.0, {}),
            "upright": RewardTerm(rewards.upright, -1.0, {}),
            "action_rate": RewardTerm(rewards.action_rate, -0.01, {}),
        }

    def bind(self, env) -> None:
        super().bind(env)
        self.default_pos = torch.as_tensor(env.info.default_joint_pos, dtype=torch.float32)

    def joint_vel(self) -> torch.Tensor:
        return self.env.state.joint_vel

    def observation_dims(self) -> dict[str, int]:
        n = len(self.action_joints)
        return {
            "joint_pos_rel": n, "joint_vel": n, "base_ang_vel_b": 3,
            "projected_gravity_b": 3, "last_action": n,
        }  # fmt: skip

    def observations(self) -> dict[str, torch.Tensor]:
        s = self.env.state
        return {
            "joint_pos_rel": s.joint_pos - self.default_pos,
            "joint_vel": s.joint_vel,
            "base_ang_vel_b": s.base_ang_vel_b,
            "projected_gravity_b": s.projected_gravity_b,
            "last_action": self.env.action.clone(),
        }

    def terminated(self) -> torch.Tensor:
        s = self.env.state
        return (s.root_pos_w[:, 2] < MIN_PELVIS_HEIGHT_M) | (s.projected_gravity_b[:, 2] > -MAX_TILT_COS)
