"""The interface every physics backend implements; envs and stages only talk to this.

A backend owns N simulations of one compiled model and exposes their data as live torch
views of shape [N, ...] (no per-env copies). The CPU backend is ``MjBatchSim`` (mjbatch); a
mujoco-warp backend for GPUs implements the same methods.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
import torch


class SimBackend(Protocol):
    num_envs: int
    decimation: int
    device: torch.device

    def field(self, name: str) -> torch.Tensor:
        """Live [N, ...] view of an MjData field (qpos, qvel, ctrl, sensordata, xpos, ...)."""

    def model_field(self, name: str) -> torch.Tensor:
        """Live [N, ...] per-env copy of an MjModel field (body_mass, geom_friction, ...)."""

    def apply_wrench(self, body: str | int, force_w: torch.Tensor, torque_w: torch.Tensor | None = None,
                     env_ids: np.ndarray | None = None) -> None:
        """Per-env external wrench [N, 3] (+ torque) in the world frame on a named body."""

    def set_const(self, env_ids: np.ndarray | None = None) -> None:
        """Recompute derived model constants after editing ``model_field`` values."""

    def step(self, nstep: int | None = None) -> torch.Tensor:
        """Advance every env by ``nstep`` (default ``decimation``) physics steps; return a bool
        [N] mask of envs that went unstable (MuJoCo warning or non-finite state) during the call."""

    def reset(self, env_ids: np.ndarray | None = None) -> None:
        """Reset these envs to the default pose (keyframe 0), zero velocity."""

    def forward(self, env_ids: np.ndarray | None = None) -> None:
        """Recompute derived quantities after writing qpos/qvel of these envs."""
