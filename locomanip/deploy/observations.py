"""Observation builder from what a robot provides, written from the exported metadata alone.

Each policy's input is the concatenation, in the metadata's layout order, of the entries
below, all float32. Conventions (the same as training, documented in the export metadata):
quaternions are (w, x, y, z); an IMU quaternion rotates IMU-frame vectors into the world;
rot6d is the first two columns of the rotation matrix; joint quantities are in the policy's
own joint order (``joint_names``).
"""

from __future__ import annotations

import numpy as np


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """(w, x, y, z) [..., 4] -> rotation matrix [..., 3, 3]."""
    w, x, y, z = np.moveaxis(np.asarray(q, dtype=np.float32), -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
    ], -2)  # fmt: skip


def rot6d(q: np.ndarray) -> np.ndarray:
    """[..., 4] -> [..., 6]: the rotation matrix's first two columns, column by column."""
    m = quat_to_matrix(q)
    return np.concatenate([m[..., :, 0], m[..., :, 1]], -1)


def euler_xyz(q: np.ndarray) -> np.ndarray:
    w, x, y, z = np.moveaxis(np.asarray(q, dtype=np.float32), -1, 0)
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return np.stack([roll, pitch, yaw], -1)


def projected_gravity(imu_quat_wxyz: np.ndarray) -> np.ndarray:
    """Unit gravity direction in the IMU frame: R^T (0, 0, -1)."""
    return -quat_to_matrix(imu_quat_wxyz)[..., 2, :]


def encode(quat: np.ndarray, encoding: str | None) -> np.ndarray:
    return (euler_xyz(quat) if encoding == "euler" else rot6d(quat)).reshape(-1)


def build(policy, state, cmd, last_action: np.ndarray, joint_index: np.ndarray, time_s: float = 0.0,
          delta_last_action: np.ndarray | None = None, pose_offset: np.ndarray | None = None) -> np.ndarray:  # fmt: skip
    """The input vector of ``policy`` (an ``OnnxPolicy``): ``state`` a ``RobotState``, ``cmd``
    the ``Commands`` (hand goals already composed with the delta policy's offsets),
    ``joint_index`` the positions of the policy's joints in ``state``'s arrays, ``time_s`` the
    controller's clock (a gait phase starts at 0 when the controller is reset). For the delta
    policy ``last_action`` is every joint's previous action (the frozen policies' outputs) and
    ``delta_last_action`` its own previous a^h. ``pose_offset``: the squat posture's offsets of
    the policy's joints [rad] (``Controller.pose_offset``), which joint_pos_rel is measured from."""
    q = np.asarray(state.joint_pos, dtype=np.float32)[joint_index]
    dq = np.asarray(state.joint_vel, dtype=np.float32)[joint_index]
    enc = policy.meta.get("orientation_encoding")
    parts = []
    for entry in policy.layout:
        k = entry["key"]
        if k == "joint_pos_rel":
            v = q - policy.default if pose_offset is None else q - policy.default - pose_offset
        elif k == "joint_vel":
            v = dq
        elif k == "last_action":
            v = last_action
        elif k == "base_ang_vel_b":
            v = state.imu_gyro
        elif k == "projected_gravity_b":
            v = projected_gravity(state.imu_quat_wxyz)
        elif k == "velocity_command":
            v = [cmd.lin_vel_x, cmd.ang_vel_z]
        elif k == "force_command":
            v = [cmd.force_n]
        elif k == "force_sign":
            zero = policy.meta.get("force_sign_obs") == "with_force" and cmd.force_n <= 0
            v = [0.0 if zero else cmd.force_sign]
        elif k == "height_command":
            v = [cmd.height_m]
        elif k == "gait_phase":
            phi = np.float32((time_s / policy.meta["gait_period_s"]) % 1.0)
            v = [np.sin(np.float32(2 * np.pi) * phi), np.cos(np.float32(2 * np.pi) * phi)]
        elif k == "hand_goal_torso":
            v = np.concatenate([np.asarray(cmd.hand_goal_pos_torso, np.float32).reshape(-1),
                                encode(cmd.hand_goal_quat_torso, enc)])  # fmt: skip
        elif k == "delta_last_action":
            v = delta_last_action
        elif k == "delta_target":
            v = np.asarray(cmd.hand_target_w, np.float32).reshape(-1)
        elif k == "delta_height_error":  # d*_z - d_z per hand: torso pose applied to the FK hand position
            p_t = np.asarray(state.hand_pos_torso, np.float32).reshape(2, 3)
            z_w = np.asarray(state.torso_pos_w, np.float32)[2] + (p_t @ quat_to_matrix(state.torso_quat_w).T)[:, 2]
            v = np.asarray(cmd.hand_target_w, np.float32).reshape(2, 3)[:, 0] - z_w
        elif k == "hand_pose_torso":
            v = np.concatenate([np.asarray(state.hand_pos_torso, np.float32).reshape(-1),
                                encode(state.hand_quat_torso, enc)])  # fmt: skip
        else:
            raise KeyError(f"{policy.stage} policy reads {k!r}, which the deploy builder does not provide")
        v = np.asarray(v, dtype=np.float32).reshape(-1)
        if v.size != entry["stop"] - entry["start"]:
            raise ValueError(f"{policy.stage}: {k} has {v.size} values, the layout says {entry['stop'] - entry['start']}")
        parts.append(v)
    return np.concatenate(parts)
