"""The per-arm query of an exported upper policy on the robot side (numpy, no torch): each arm's
action from one ONNX call on a batch of two mirrored inputs, as ``rl.per_arm.PerArmQuery`` asks
the network in training (``stage.upper_query=per_arm``; the mirror is ``robot/arm_mirror.py``)."""

from __future__ import annotations

import numpy as np

from locomanip.robot import arm_mirror

QUERIES = arm_mirror.QUERIES


class PerArmPolicy:
    """``PerArmPolicy(policy)``: called like ``policy`` (obs [d] -> action [14]); every other
    attribute is ``policy``'s, so the controller treats it as the policy it wraps."""

    def __init__(self, policy) -> None:
        enc = policy.meta.get("orientation_encoding")
        if enc != "rot6d":
            raise ValueError(f"{policy.stage}: upper_query=per_arm needs the rot6d goal encoding, "
                             f"its metadata says {enc!r}")  # fmt: skip
        self.policy = policy
        self.layout = [(e["key"], int(e["start"]), int(e["stop"])) for e in policy.layout]
        arm_mirror.check_layout(self.layout, f"{policy.stage}: upper_query=per_arm")
        if policy.act_dim != 14:
            raise ValueError(f"{policy.stage}: upper_query=per_arm needs a 14-joint arm action, it has {policy.act_dim}")
        self.sign = arm_mirror.SIGN.astype(np.float32)
        self.reflect = arm_mirror.REFLECT.astype(np.float32)

    def __getattr__(self, name):
        if name == "policy":  # not yet set (copy, unpickling): no recursion
            raise AttributeError(name)
        return getattr(self.policy, name)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        x = np.asarray(obs, dtype=np.float32)
        both = np.stack([arm_mirror.mirrored(x, self.layout, side, self.sign, self.reflect, np.concatenate)
                         for side in (0, 1)])  # fmt: skip
        out = self.policy(both)
        return np.concatenate((out[0, :7], out[1, 7:]))
