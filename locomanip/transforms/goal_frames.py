"""Heading-frame hand goals to the torso frame, at action time (delta-command stage)."""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from torchrl.envs import Transform

from locomanip.mdp.delta import goal_heading_to_torso
from locomanip.mdp.math import quat_from_euler_xyz, yaw_of
from locomanip.mdp.observations import encode_quat


class HeadingGoalToTorso(Transform):
    """Reads the composed goal G^u [N, 2, 6] (``goal_key``, heading frame: x, y, world z,
    roll, pitch, yaw) and writes the frozen upper policy's input ``out_key`` [N, 2 x 3 + 2 x k]
    (torso-frame positions, then orientations in ``encoding``), using the robot's current torso
    pose from ``base_env.state``. Runs on the way in (before the frozen upper policy reads it).

    ``torso_frame_height_m`` (None in training): when set, the goal is converted as if the
    torso stood upright at that height under its current x, y and yaw, so the upper policy's
    torso-frame goal stays constant while the torso bobs and tilts: the paper's "without the
    delta-command policy" baseline (a goal held in the torso frame), which the scenarios
    report beside the a^h = 0 one."""

    def __init__(self, base_env, goal_key: str = "hand_goal_w", out_key: str = "upper_hand_goal_torso",
                 encoding: str = "rot6d") -> None:  # fmt: skip
        super().__init__(in_keys=[], out_keys=[], in_keys_inv=[goal_key], out_keys_inv=[out_key])
        self.base_env, self.goal_key, self.out_key, self.encoding = base_env, goal_key, out_key, encoding
        self.torso_frame_height_m: float | None = None
        self.last_goal_torso: tuple[torch.Tensor, torch.Tensor] | None = None  # what the upper policy was last given

    def _inv_call(self, tensordict: TensorDictBase) -> TensorDictBase:
        s = self.base_env.state
        torso_pos, torso_quat = s.torso_pos_w, s.torso_quat_w
        if self.torso_frame_height_m is not None:
            torso_pos = torso_pos.clone()
            torso_pos[:, 2] = self.torso_frame_height_m
            torso_quat = quat_from_euler_xyz(torch.zeros_like(torso_pos[:, 0]), torch.zeros_like(torso_pos[:, 0]),
                                             yaw_of(torso_quat))  # fmt: skip
        pos, quat = goal_heading_to_torso(tensordict.get(self.goal_key), torso_pos, torso_quat)
        self.last_goal_torso = (pos, quat)
        tensordict.set(self.out_key, torch.cat((pos.flatten(1), encode_quat(quat, self.encoding)), -1))
        return tensordict
