"""Reward terms: ``fn(env, **params) -> Tensor[N]``, unweighted, picked by name
(``REWARDS``); the weight and params live in the stage config (``stage.rewards.<name>``).
Sign conventions follow the paper's Table II: penalties are returned positive and get
negative weights."""

from __future__ import annotations

import torch

from locomanip.mdp.math import quat_error_angle


def alive(env) -> torch.Tensor:
    return torch.ones(env.num_envs)


def upright(env) -> torch.Tensor:
    """||g_xy||^2 of the projected gravity ("straight body" in Table II)."""
    return env.state.projected_gravity_b[:, :2].square().sum(-1)


def action_rate(env) -> torch.Tensor:
    """||a_t - a_{t-1}||^2."""
    return (env.action - env.last_action).square().sum(-1)


def joint_vel_l2(env) -> torch.Tensor:
    """||qdot||^2 of the actuated joints (the arms on the fixed-torso model)."""
    return env.state.joint_vel.square().sum(-1)


def self_collision(env, threshold_n: float = 1.0) -> torch.Tensor:
    """1 where any body carries a contact force above ``threshold_n`` [N]. On the fixed-torso
    model there is no floor, so every contact is a self-collision."""
    return (env.state.contact_force_norm().amax(dim=-1) > threshold_n).float()


# --- the heuristic reward of the upper body (Eq. 6-8) --------------------------------------
def heuristic_joint(env, sigma: float, command: str = "hand_goal") -> torch.Tensor:
    """r_joint = exp(-||q^u - q^{u*}|| / sigma^2), as the paper writes it (norm, not squared);
    the phase curriculum sets ``sigma``."""
    goal = env.task.command(command)
    err = (env.state.joint_pos - goal.joint_pos).norm(dim=-1)
    return torch.exp(-err / sigma**2)


def heuristic_pose(env, command: str = "hand_goal") -> torch.Tensor:
    """r_pose = sum_i ||d*_i - d_i|| + 1/2 sum_i ||Log(eta_i conj(eta*_i))||, i in {L, R}:
    a distance [m + rad], so its weight alpha_pose is negative."""
    pos_err, ori_err = env.task.command(command).tracking_errors()
    return pos_err.sum(-1) + 0.5 * ori_err.sum(-1)


REWARDS = {
    "alive": alive, "upright": upright, "action_rate": action_rate, "joint_vel": joint_vel_l2,
    "collision": self_collision, "heuristic_joint": heuristic_joint, "heuristic_pose": heuristic_pose,
}  # fmt: skip

__all__ = ["REWARDS", "quat_error_angle", *REWARDS]
