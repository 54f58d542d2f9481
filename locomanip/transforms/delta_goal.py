"""The goal composition F of the delta-command stage (paper Sec. III-D)."""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from torchrl.data import Bounded
from torchrl.envs import Transform

# per hand: [x, y, z, roll, pitch, yaw] in the world frame [m, rad]; F edits z, roll, pitch
GOAL_DIM = 6
EDITED = (2, 3, 4)
DELTA_DIM = 2 * len(EDITED)  # a^h: height, roll, pitch of the left hand, then the right


class DeltaGoal(Transform):
    """G^u = F(G^u_ref, a^h): adds a^h to the height, roll and pitch of each hand's
    world-frame goal and leaves x, y and yaw as they are.

    The learner's action is ``[a^h (6), rest]``: a^h goes to ``delta_key`` and into the goal,
    ``rest`` (empty when frozen policies fill every joint) stays the ``"action"`` for the
    transforms inside this one. ``ref_key`` holds G^u_ref [N, 2, 6] (left, right; x, y, z,
    roll, pitch, yaw), ``goal_key`` receives G^u. ``scale`` maps the action to metres and
    radians (Table I's delta action scale 0.1); ``limit`` bounds the spec.
    """

    def __init__(self, ref_key: str = "hand_goal_ref_w", goal_key: str = "hand_goal_w",
                 delta_key: str = "delta_action", scale: float = 0.1, limit: float = 10.0, on_delta=None) -> None:  # fmt: skip
        super().__init__(in_keys=[], out_keys=[], in_keys_inv=["action"], out_keys_inv=["action"])
        self.ref_key, self.goal_key, self.delta_key = ref_key, goal_key, delta_key
        self.scale, self.limit = scale, limit
        # optional callable(delta [N, 6], clipped action units): where the env's terms read a^h
        self.on_delta = on_delta

    @staticmethod
    def compose(ref: torch.Tensor, delta: torch.Tensor) -> torch.Tensor:
        """F itself: ref [..., 2, 6] (or flat [..., 12]), delta [..., 6] (already in m / rad)."""
        if ref.shape[-1] == 2 * GOAL_DIM:
            ref = ref.reshape(*ref.shape[:-1], 2, GOAL_DIM)
        out = ref.clone()
        out[..., list(EDITED)] += delta.reshape(*delta.shape[:-1], 2, len(EDITED))
        return out

    def transform_action_spec(self, action_spec):
        spec = action_spec["action"] if "action" in action_spec.keys() else action_spec  # noqa: SIM118
        rest = spec.shape[-1]
        low = torch.cat([torch.full((*spec.shape[:-1], DELTA_DIM), -self.limit), spec.space.low.float()], -1)
        high = torch.cat([torch.full((*spec.shape[:-1], DELTA_DIM), self.limit), spec.space.high.float()], -1)
        new = Bounded(low=low, high=high, shape=(*spec.shape[:-1], DELTA_DIM + rest), dtype=spec.dtype)
        if "action" in action_spec.keys():  # noqa: SIM118 (a TensorSpec, not a dict)
            action_spec = action_spec.clone()
            action_spec["action"] = new
            return action_spec
        return new

    def _inv_call(self, tensordict: TensorDictBase) -> TensorDictBase:
        action = tensordict.get("action")
        delta = action[..., :DELTA_DIM].clamp(-self.limit, self.limit)
        tensordict.set(self.delta_key, delta)
        if self.on_delta is not None:
            self.on_delta(delta)
        tensordict.set(self.goal_key, self.compose(tensordict.get(self.ref_key), self.scale * delta))
        tensordict.set("action", action[..., DELTA_DIM:])
        return tensordict
