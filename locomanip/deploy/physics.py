"""What the simulated robots of sim2sim and the bridge share: the training fall rule and the
base's velocity in its own frame (free joint first in every model variant)."""

from __future__ import annotations

import mujoco
import numpy as np

MIN_PELVIS_Z_M, MAX_TILT_COS = 0.4, 0.5  # the training fall rule


def base_velocity_and_fall(data: mujoco.MjData, root_q: int, root_v: int) -> tuple[np.ndarray, bool]:
    """(base-frame linear velocity [3], whether the fall rule holds)."""
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, data.qpos[root_q + 3 : root_q + 7])
    rot = rot.reshape(3, 3)
    v_b = rot.T @ data.qvel[root_v : root_v + 3]
    return v_b, bool(data.qpos[root_q + 2] < MIN_PELVIS_Z_M or rot[2, 2] < MAX_TILT_COS)
