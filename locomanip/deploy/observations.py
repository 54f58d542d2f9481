"""Observation builder from what a robot provides, written from the exported metadata alone.

Each policy's input is the concatenation, in the metadata's layout order, of the entries
below, all float32. Conventions (the same as training, documented in the export metadata):
quaternions are (w, x, y, z); an IMU quaternion rotates IMU-frame vectors into the world;
rot6d is the first two columns of the rotation matrix; joint quantities are in the policy's
own joint order (``joint_names``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from locomanip.obs_names import history_base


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


@dataclass
class Inputs:
    """What one observation entry may read on a tick (``build``'s arguments, with the policy's
    joint positions and velocities already picked out)."""

    policy: object  # an OnnxPolicy
    state: object  # a RobotState
    cmd: object  # Commands
    q: np.ndarray  # [n] the policy's joints' positions, rad
    dq: np.ndarray  # [n] rad/s
    last_action: np.ndarray
    time_s: float
    delta_last_action: np.ndarray | None
    pose_offset: np.ndarray | None
    height_error_integral: np.ndarray | None = None  # [2] m s, kept by the Controller
    history: dict | None = None  # <key>_history -> [frames, d] as of the previous tick, kept by the Controller
    history_out: dict | None = None  # filled with this tick's [frames, d] of each history input

    @property
    def encoding(self) -> str | None:
        return self.policy.meta.get("orientation_encoding")


def _joint_pos_rel(x: Inputs):
    p = x.policy
    return x.q - p.default if x.pose_offset is None else x.q - p.default - x.pose_offset


def _force_sign(x: Inputs):
    zero = x.policy.meta.get("force_sign_obs") == "with_force" and x.cmd.force_n <= 0
    return [0.0 if zero else x.cmd.force_sign]


def _gait_phase(x: Inputs):
    phi = np.float32((x.time_s / x.policy.meta["gait_period_s"]) % 1.0)
    return [np.sin(np.float32(2 * np.pi) * phi), np.cos(np.float32(2 * np.pi) * phi)]


def _hand_goal_torso(x: Inputs):
    return np.concatenate([np.asarray(x.cmd.hand_goal_pos_torso, np.float32).reshape(-1),
                           encode(x.cmd.hand_goal_quat_torso, x.encoding)])  # fmt: skip


def delta_height_error(state, cmd) -> np.ndarray:
    """d*_z - d_z per hand [2]: the torso pose applied to the FK hand position."""
    p_t = np.asarray(state.hand_pos_torso, np.float32).reshape(2, 3)
    z_w = np.asarray(state.torso_pos_w, np.float32)[2] + (p_t @ quat_to_matrix(state.torso_quat_w).T)[:, 2]
    return np.asarray(cmd.hand_target_w, np.float32).reshape(2, 3)[:, 0] - z_w


# the input whose value the Controller keeps between ticks (the delta stage's INTEGRAL_KEY)
INTEGRAL_KEY = "delta_height_error_integral"


def _height_error_integral(x: Inputs):
    if x.height_error_integral is None:
        raise ValueError(f"the input {INTEGRAL_KEY} is kept by the Controller; build() needs it passed")
    return x.height_error_integral


def _hand_pose_torso(x: Inputs):
    return np.concatenate([np.asarray(x.state.hand_pos_torso, np.float32).reshape(-1),
                           encode(x.state.hand_quat_torso, x.encoding)])  # fmt: skip


# every observation key an exported policy's layout may name -> how the robot side computes it;
# a policy of any stage is served by name, so a new stage that reads these keys needs no edit
# here, and a new key is one entry (tests/unit/test_export.py checks every training key has one)
OBSERVATIONS: dict[str, Callable[[Inputs], object]] = {
    "joint_pos_rel": _joint_pos_rel,
    "joint_vel": lambda x: x.dq,
    "last_action": lambda x: x.last_action,
    "base_ang_vel_b": lambda x: x.state.imu_gyro,
    "projected_gravity_b": lambda x: projected_gravity(x.state.imu_quat_wxyz),
    "velocity_command": lambda x: [x.cmd.lin_vel_x, x.cmd.ang_vel_z],
    "force_command": lambda x: [x.cmd.force_n],
    "force_sign": _force_sign,
    "height_command": lambda x: [x.cmd.height_m],
    "gait_phase": _gait_phase,
    "hand_goal_torso": _hand_goal_torso,
    "delta_last_action": lambda x: x.delta_last_action,
    "delta_target": lambda x: np.asarray(x.cmd.hand_target_w, np.float32).reshape(-1),
    "delta_height_error": lambda x: delta_height_error(x.state, x.cmd),
    INTEGRAL_KEY: _height_error_integral,
    "hand_pose_torso": _hand_pose_torso,
}
# the keys that read the robot's hand poses from its state (RobotState.hand_pos_torso / quat)
READS_HANDS = ("hand_pose_torso", "delta_height_error", INTEGRAL_KEY)


def _history(x: Inputs, key: str, base: str) -> np.ndarray:
    """A ``<base>_history`` input: the previous tick's frames shifted by one, this tick's value
    last; every slot this tick's value where there is no previous (the first tick after a
    reset, as training's ``ObservationHistory`` pads from a reset)."""
    frames = int(x.policy.meta.get("obs_history_frames") or 0)
    if frames < 2:
        raise ValueError(f"{x.policy.stage} policy reads {key!r} but its export has obs_history_frames={frames}")
    now = np.asarray(OBSERVATIONS[base](x), dtype=np.float32).reshape(1, -1)
    prev = None if x.history is None else x.history.get(key)
    new = np.repeat(now, frames, 0) if prev is None else np.concatenate([prev[1:], now], 0)
    if x.history_out is not None:
        x.history_out[key] = new
    return new


def build(policy, state, cmd, last_action: np.ndarray, joint_index: np.ndarray, time_s: float = 0.0,
          delta_last_action: np.ndarray | None = None, pose_offset: np.ndarray | None = None,
          height_error_integral: np.ndarray | None = None, history: dict | None = None,
          history_out: dict | None = None) -> np.ndarray:  # fmt: skip
    """The input vector of ``policy`` (an ``OnnxPolicy``): ``state`` a ``RobotState``, ``cmd``
    the ``Commands`` (hand goals already composed with the delta policy's offsets),
    ``joint_index`` the positions of the policy's joints in ``state``'s arrays, ``time_s`` the
    controller's clock (a gait phase starts at 0 when the controller is reset). For the delta
    policy ``last_action`` is every joint's previous action (the frozen policies' outputs) and
    ``delta_last_action`` its own previous a^h. ``pose_offset``: the squat posture's offsets of
    the policy's joints [rad] (``Controller.pose_offset``), which joint_pos_rel is measured from.
    ``height_error_integral``: this tick's [2] integral of the hand-height errors
    (``Controller.height_error_integral``), for a delta policy that reads it. ``history``: each
    ``<key>_history`` input's [frames, d] as of the previous clean tick (``Controller.history``;
    None or a missing key: the first tick after a reset); ``history_out``, if given, receives
    this tick's, which the caller keeps once the tick is clean."""
    x = Inputs(policy, state, cmd, np.asarray(state.joint_pos, dtype=np.float32)[joint_index],
               np.asarray(state.joint_vel, dtype=np.float32)[joint_index], last_action, time_s,
               delta_last_action, pose_offset, height_error_integral, history, history_out)  # fmt: skip
    parts = []
    for entry in policy.layout:
        k = entry["key"]
        base = history_base(k)
        if k not in OBSERVATIONS and base not in OBSERVATIONS:
            raise KeyError(f"{policy.stage} policy reads {k!r}, which the deploy builder does not provide")
        v = (np.asarray(OBSERVATIONS[k](x), dtype=np.float32) if k in OBSERVATIONS else _history(x, k, base)).reshape(-1)
        if v.size != entry["stop"] - entry["start"]:
            raise ValueError(f"{policy.stage}: {k} has {v.size} values, the layout says {entry['stop'] - entry['start']}")
        parts.append(v)
    return np.concatenate(parts)
