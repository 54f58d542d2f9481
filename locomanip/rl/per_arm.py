"""Per-arm mirrored queries of an upper policy (ours; ``stage.upper_query=per_arm``).

Alg. 1 mirrors the left arm's goal onto the right, so an upper policy only ever sees goal pairs
that are mirror images, and it learns to read both goals together. Asked for two different
goals at once (a "T" with the left hand and a "J" with the right), each hand drifts after the
other's goal. This wrapper asks the same network twice per step, each time in a situation it
was trained on: for the left arm, the right arm's inputs (its joints, velocities, last action,
goal and, if the policy reads it, its pose) are replaced by the mirror image of the left's; for
the right arm, the other way round. Each arm keeps its own half of its query's action. On a
mirror-symmetric input both queries equal the input, so the wrapper changes nothing there.

Mirror images: a joint value maps by ``g1.ARM_MIRROR_SIGN`` (the default pose is symmetric, so
``joint_pos_rel`` maps the same way); a pose reflects through the torso's x-z plane, p -> M p
and R -> M R M with M = diag(1, -1, 1), so the rot6d columns (R e_x, R e_y) map to
(M c0, -M c1).
"""

from __future__ import annotations

import torch

from locomanip.robot import g1

JOINT_KEYS = ("joint_pos_rel", "joint_vel", "last_action")
POSE_KEYS = ("hand_goal_torso", "hand_pose_torso")
QUERIES = ("joint", "per_arm")


class PerArmQuery(torch.nn.Module):
    """``net``: obs [N, d] -> (loc [N, 14], scale); ``obs_keys`` / ``obs_dims``: its input layout."""

    def __init__(self, net: torch.nn.Module, obs_keys: list[str], obs_dims: list[int], encoding: str = "rot6d") -> None:
        super().__init__()
        unknown = [k for k in obs_keys if k not in JOINT_KEYS + POSE_KEYS]
        if unknown:
            raise ValueError(f"upper_query=per_arm: the policy reads {unknown}, which have no mirror image here; "
                             f"allowed inputs: {list(JOINT_KEYS + POSE_KEYS)}")  # fmt: skip
        if encoding != "rot6d":
            raise ValueError(f"upper_query=per_arm: orientation encoding {encoding!r}; only 'rot6d' is mirrored")
        self.net = net
        self.layout: list[tuple[str, int, int]] = []
        start = 0
        for k, d in zip(obs_keys, obs_dims, strict=True):
            want = 14 if k in JOINT_KEYS else 18
            if d != want:
                raise ValueError(f"upper_query=per_arm: input {k!r} has {d} values, expected {want}")
            self.layout.append((k, start, start + d))
            start += d
        self.register_buffer("sign", torch.as_tensor(g1.ARM_MIRROR_SIGN, dtype=torch.float32))
        self.register_buffer("m", torch.tensor([1.0, -1.0, 1.0]))

    def _pose_mirror(self, pos: torch.Tensor, rot6d: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return pos * self.m, torch.cat((rot6d[..., :3] * self.m, -rot6d[..., 3:] * self.m), -1)

    def symmetric(self, obs: torch.Tensor, side: int) -> torch.Tensor:
        """``obs`` with the other arm's inputs replaced by the mirror image of arm ``side``'s
        (0 left, 1 right)."""
        parts = []
        for k, a, b in self.layout:
            x = obs[..., a:b]
            if k in JOINT_KEYS:
                own = x[..., 7 * side:7 * side + 7]
                pair = (own, own * self.sign) if side == 0 else (own * self.sign, own)
                parts.append(torch.cat(pair, -1))
            else:  # positions [L 3, R 3], then rot6d [L 6, R 6]
                pos, rot = x[..., 3 * side:3 * side + 3], x[..., 6 + 6 * side:12 + 6 * side]
                pm, rm = self._pose_mirror(pos, rot)
                p2, r2 = ((pos, pm), (rot, rm)) if side == 0 else ((pm, pos), (rm, rot))
                parts.append(torch.cat((*p2, *r2), -1))
        return torch.cat(parts, -1)

    def forward(self, obs: torch.Tensor):
        loc_left, scale = self.net(self.symmetric(obs, 0))
        loc_right, _ = self.net(self.symmetric(obs, 1))
        return torch.cat((loc_left[..., :7], loc_right[..., 7:]), -1), scale
