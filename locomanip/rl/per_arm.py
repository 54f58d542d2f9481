"""Per-arm mirrored queries of an upper policy (ours; ``stage.upper_query=per_arm``).

Alg. 1 mirrors the left arm's goal onto the right, so an upper policy only ever sees goal pairs
that are mirror images, and it learns to read both goals together. Asked for two different
goals at once (a "T" with the left hand and a "J" with the right), each hand drifts after the
other's goal. This wrapper asks the same network twice per step, each time in a situation it
was trained on: for the left arm, the right arm's inputs (its joints, velocities, last action,
goal and, if the policy reads it, its pose) are replaced by the mirror image of the left's; for
the right arm, the other way round. Each arm keeps its own half of its query's action. On a
mirror-symmetric input both queries equal the input, so the wrapper changes nothing there.

Mirror images (``robot/arm_mirror.py``, shared with the deployed controller's
``deploy/per_arm.py``): a joint value maps by ``g1.ARM_MIRROR_SIGN`` (the default pose is
symmetric, so ``joint_pos_rel`` maps the same way); a pose reflects through the torso's x-z
plane.
"""

from __future__ import annotations

import torch

from locomanip.robot import arm_mirror

JOINT_KEYS, POSE_KEYS, QUERIES = arm_mirror.JOINT_KEYS, arm_mirror.POSE_KEYS, arm_mirror.QUERIES


class PerArmQuery(torch.nn.Module):
    """``net``: obs [N, d] -> (loc [N, 14], scale); ``obs_keys`` / ``obs_dims``: its input layout."""

    def __init__(self, net: torch.nn.Module, obs_keys: list[str], obs_dims: list[int], encoding: str = "rot6d") -> None:
        super().__init__()
        if encoding != "rot6d":
            raise ValueError(f"upper_query=per_arm: orientation encoding {encoding!r}; only 'rot6d' is mirrored")
        self.net = net
        self.layout: list[tuple[str, int, int]] = []
        start = 0
        for k, d in zip(obs_keys, obs_dims, strict=True):
            self.layout.append((k, start, start + d))
            start += d
        arm_mirror.check_layout(self.layout, "upper_query=per_arm")
        self.register_buffer("sign", torch.as_tensor(arm_mirror.SIGN, dtype=torch.float32))
        self.register_buffer("m", torch.as_tensor(arm_mirror.REFLECT, dtype=torch.float32))

    def symmetric(self, obs: torch.Tensor, side: int) -> torch.Tensor:
        """``obs`` with the other arm's inputs replaced by the mirror image of arm ``side``'s
        (0 left, 1 right)."""
        return arm_mirror.mirrored(obs, self.layout, side, self.sign, self.m, torch.cat)

    def forward(self, obs: torch.Tensor):
        loc_left, scale = self.net(self.symmetric(obs, 0))
        loc_right, _ = self.net(self.symmetric(obs, 1))
        return torch.cat((loc_left[..., :7], loc_right[..., 7:]), -1), scale


def query_wrapper(query: str, actor, ckpt: dict) -> PerArmQuery | None:
    """The wrapper ``FrozenPolicyAction(query=)`` takes for ``stage.upper_query=query`` over the
    frozen upper ``actor`` (``rl.policy.load_actor(ckpt)``); None for the paper's one query."""
    if query != "per_arm":
        return None
    from locomanip.rl.policy import orientation_encoding

    return PerArmQuery(actor.net, actor.obs_keys, actor.obs_dims, orientation_encoding(ckpt))
