"""The per-arm query's mirror, shared by training (``rl/per_arm.py``, torch) and the deployed
controller (``deploy/per_arm.py``, numpy): one policy input with the other arm's entries
replaced by the mirror image of one arm's.

The input is a concatenation of entries (key, start, stop). A joint entry (``JOINT_KEYS``, 14
values: the left arm's 7, then the right's) maps by ``g1.ARM_MIRROR_SIGN``; a pose entry
(``POSE_KEYS``, 18 values: positions left 3, right 3, then rot6d left 6, right 6) reflects
through the torso's x-z plane, p -> M p and R -> M R M with M = diag(1, -1, 1), so the rot6d
columns (R e_x, R e_y) map to (M c0, -M c1). Written with slicing, products and ``cat`` only,
so a torch tensor and a numpy array take the same code.
"""

from __future__ import annotations

import numpy as np

from locomanip.robot import g1

# how an upper policy is asked (``stage.upper_query``, the letters' ``query``, the export's
# ``query_of``): one query for both arms (the paper) or one per arm
QUERIES = ("joint", "per_arm")
JOINT_KEYS = ("joint_pos_rel", "joint_vel", "last_action")
POSE_KEYS = ("hand_goal_torso", "hand_pose_torso")
JOINT_DIM, POSE_DIM = 14, 18
REFLECT = np.array([1.0, -1.0, 1.0])  # M's diagonal


def check_layout(layout: list[tuple[str, int, int]], what: str) -> None:
    """One line naming the entry a per-arm query cannot mirror."""
    for k, a, b in layout:
        if k not in JOINT_KEYS + POSE_KEYS:
            raise ValueError(f"{what}: the policy reads {k!r}, which has no mirror image here; "
                             f"allowed inputs: {list(JOINT_KEYS + POSE_KEYS)}")  # fmt: skip
        want = JOINT_DIM if k in JOINT_KEYS else POSE_DIM
        if b - a != want:
            raise ValueError(f"{what}: input {k!r} has {b - a} values, expected {want}")


def mirrored(obs, layout: list[tuple[str, int, int]], side: int, sign, reflect, cat):
    """``obs`` [..., d] with the other arm's entries replaced by the mirror image of arm
    ``side``'s (0 left, 1 right). ``sign`` = ``g1.ARM_MIRROR_SIGN`` and ``reflect`` =
    ``REFLECT`` as ``obs``'s array type; ``cat(list, axis=-1)`` its concatenation."""
    parts = []
    for k, a, b in layout:
        x = obs[..., a:b]
        if k in JOINT_KEYS:
            own = x[..., 7 * side:7 * side + 7]
            pair = (own, own * sign) if side == 0 else (own * sign, own)
            parts.append(cat(list(pair), -1))
        else:  # positions [L 3, R 3], then rot6d [L 6, R 6]
            pos, rot = x[..., 3 * side:3 * side + 3], x[..., 6 + 6 * side:12 + 6 * side]
            pm, rm = pos * reflect, cat([rot[..., :3] * reflect, -rot[..., 3:] * reflect], -1)
            p2, r2 = ((pos, pm), (rot, rm)) if side == 0 else ((pm, pos), (rm, rot))
            parts.append(cat([*p2, *r2], -1))
    return cat(parts, -1)


SIGN = g1.ARM_MIRROR_SIGN
