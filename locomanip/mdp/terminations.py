"""Termination terms: ``fn(env, **params) -> bool Tensor[N]``, picked by name. The time-out is
the env's own ``truncated``, not a term."""

from __future__ import annotations

import torch


def fell(env, min_pelvis_height_m: float = 0.4, max_tilt_cos: float = 0.5) -> torch.Tensor:
    """The pelvis is below ``min_pelvis_height_m`` or the IMU's gravity z-component is above
    -``max_tilt_cos`` (tilted more than acos(max_tilt_cos), 60 deg by default)."""
    s = env.state
    return (s.root_pos_w[:, 2] < min_pelvis_height_m) | (s.projected_gravity_b[:, 2] > -max_tilt_cos)


TERMINATIONS = {"fell": fell}
