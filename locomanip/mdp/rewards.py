"""Reward terms shared by the stages: ``fn(task, **params) -> Tensor[N]``, unweighted.

A term reads the task's env state; the weight lives in the stage config. Sign conventions
follow the paper's Table II: penalties are returned positive and get negative weights.
"""

from __future__ import annotations

import torch


def alive(task) -> torch.Tensor:
    return torch.ones(task.env.num_envs)


def upright(task) -> torch.Tensor:
    """||g_xy||^2 of the projected gravity ("straight body" in Table II)."""
    return task.env.state.projected_gravity_b[:, :2].square().sum(-1)


def action_rate(task) -> torch.Tensor:
    """||a_t - a_{t-1}||^2."""
    env = task.env
    return (env.action - env.last_action).square().sum(-1)


def joint_vel_l2(task) -> torch.Tensor:
    """||qdot||^2 of the joints the task acts on."""
    return task.joint_vel().square().sum(-1)


def self_collision(task, threshold_n: float = 1.0) -> torch.Tensor:
    """1 where any body carries a contact force above ``threshold_n`` [N]. On the fixed-torso
    model there is no floor, so every contact is a self-collision."""
    return (task.env.state.contact_force_norm().amax(dim=-1) > threshold_n).float()
